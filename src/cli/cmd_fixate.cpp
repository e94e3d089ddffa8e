// strabo fixate: static inverse problem for one gaze.
#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "control/fixation.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "results/results.hpp"

namespace strabo::cli {

FixationTarget parseFixationTarget(const std::string& gaze, const std::string& torsion) {
  const auto g = parsePair(gaze, "--gaze");
  FixationTarget t;
  t.horizontal_deg = g[0];
  t.vertical_deg = g[1];
  if (torsion == "listing") t.torsion = TorsionMode::Listing;
  else if (torsion == "free") t.torsion = TorsionMode::Free;
  else {
    char* end = nullptr;
    t.torsion_deg = std::strtod(torsion.c_str(), &end);
    if (torsion.empty() || *end != '\0' || !std::isfinite(t.torsion_deg))
      throw Error("--torsion: '" + torsion + "' must be listing, free or a Fick torsion in degrees");
    t.torsion = TorsionMode::Fixed;
  }
  return t;
}

Json fixationJson(const OrbitMechanics& mech, const FixationResult& r) {
  const auto& model = mech.model();
  Json j;
  j["target"] = orientationJson(r.target_q, model.eye);
  j["target_quaternion"] = quaternionJson(r.target_q);
  Json st = stateJson(mech, r.achieved.pose, r.strand_innervation);
  for (auto it = st.begin(); it != st.end(); ++it) j[it.key()] = it.value();
  j["error_deg"] = roundTo(r.error_deg, 6);
  j["converged"] = r.converged;
  Json lb = Json::object();
  for (std::size_t m = 0; m < model.muscles.size(); ++m) lb[model.muscles[m].name] = roundTo(r.lower_bound[m], 6);
  j["innervation_lower_bound"] = lb;
  j["solver"] = {{"qp_iterations", r.iterations},
                 {"equilibrium_residual_torque_mNmm", r.achieved.residual_torque_mNmm}};
  return j;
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
    Json body = fixationJson(mech, r);
    for (auto it = body.begin(); it != body.end(); ++it) j[it.key()] = it.value();
    writeJsonAtomic(out, j);
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("fixate", "static inverse: innervations that hold a gaze (Ipopt)", &runFixate);
}  // namespace strabo::cli
