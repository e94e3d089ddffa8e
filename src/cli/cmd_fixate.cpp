// strabo fixate: static inverse problem for one gaze.
#include "api/api.hpp"
#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "control/fixation.hpp"
#include "core/json.hpp"

namespace strabo::cli {

FixationTarget parseFixationTarget(const std::string& gaze, const std::string& torsion) {
  const auto g = parsePair(gaze, "--gaze");
  return api::fixationTarget(g[0], g[1], torsion);
}

namespace {

int runFixate(int argc, char** argv) {
  CLI::App app("Static inverse problem: the innervations that hold the eye at a gaze with least "
               "effort (min Σa², torque balance, a0·c_p ≤ a ≤ 1; Wei 2011 Eq 5.3). 'achieved' is "
               "the forward equilibrium of the solved innervations.",
               "strabo fixate");
  ModelArgs margs;
  std::string gaze, torsion = "listing", out;
  double pmax = 30;
  addModelArgs(app, margs);
  addClinicalArgs(app, margs);
  app.add_option("--gaze", gaze, "H,V eye-relative Fick degrees (H + = abduction, V + = elevation)")->required();
  app.add_option("--torsion", torsion, "listing (default) | free | Fick torsion in degrees");
  app.add_option("--p-max", pmax, "off-direction position (deg) where the tonic floor reaches 0")->default_val(30);
  app.add_option("--out", out, "result JSON")->required();
  std::string qp = "ipopt";
  app.add_option("--qp", qp, "QP solver: ipopt (interior point) | active-set (exact, Eigen)")->default_val("ipopt");
  app.footer("Example:\n  strabo fixate models/normal_idealized.urdf --gaze -20,10 --torsion listing --out fix.json");
  return runApp(app, argc, argv, [&] {
    const Model model = loadModel(margs);
    const OrbitMechanics mech(model);
    FixationOptions opt;
    opt.p_max_deg = pmax;
    opt.qp.method = parseQpMethod(qp);
    const FixationResult r = solveFixation(mech, parseFixationTarget(gaze, torsion), opt);
    Json j;
    j["model"] = margs.path;
    j["eye"] = eyeSideName(model.eye);
    Json body = api::fixationJson(mech, r);
    for (auto it = body.begin(); it != body.end(); ++it) j[it.key()] = it.value();
    writeJsonAtomic(out, j);
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("fixate", "static inverse: innervations that hold a gaze (Ipopt)", &runFixate);
}  // namespace strabo::cli
