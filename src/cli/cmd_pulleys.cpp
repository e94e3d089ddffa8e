// strabo pulleys: pulley and insertion positions at a gaze.
#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "control/fixation.hpp"
#include "core/json.hpp"
#include "results/results.hpp"

namespace strabo::cli {

FixationTarget parseFixationTarget(const std::string& gaze, const std::string& torsion);  // cmd_fixate.cpp

namespace {

int runPulleys(int argc, char** argv) {
  CLI::App app("Pulley and insertion positions (head frame, mm, origin at the globe centre) when the "
               "eye fixates a gaze (static inverse, Listing's torsion), with their travel from "
               "primary position along the antero-posterior axis (y) — the quantity of the "
               "active-pulley hypothesis (Kono et al. 2002; Demer 2003: rectus pulleys travel about "
               "as far as their insertions).",
               "strabo pulleys");
  ModelArgs margs;
  std::string gaze, out;
  addModelArgs(app, margs);
  addClinicalArgs(app, margs);
  app.add_option("--gaze", gaze, "H,V eye-relative Fick degrees")->required();
  app.add_option("--out", out, "result JSON (default: standard output)");
  app.footer("Example:\n  strabo pulleys models/normal_idealized.urdf --gaze 0,24 --pulleys idealized --out p.json");
  return runApp(app, argc, argv, [&] {
    const Model model = loadModel(margs);
    const OrbitMechanics mech(model);
    const FixationResult r = solveFixation(mech, parseFixationTarget(gaze, "listing"));
    OrbitPose p0;
    p0.pulley_s_mm = mech.equilibratePulleys(p0.q_HG);
    const auto paths = mech.paths(r.achieved.pose), paths0 = mech.paths(p0);
    Json j;
    j["model"] = margs.path;
    j["eye"] = eyeSideName(model.eye);
    j["achieved"] = orientationJson(r.achieved.pose.q_HG, model.eye);
    Json pul = pulleysJson(mech, r.achieved.pose, nullptr), pul0 = pulleysJson(mech, p0, nullptr);
    for (auto it = pul.begin(); it != pul.end(); ++it)
      it.value()["ap_travel_mm"] =
          roundTo(it.value()["position_mm"][1].get<double>() - pul0[it.key()]["position_mm"][1].get<double>(), 4);
    j["pulleys"] = pul;
    Json ins = Json::object();
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      Json e;
      e["position_mm"] = vec3Json(paths[m].insertion_H_mm);
      e["ap_travel_mm"] = roundTo(paths[m].insertion_H_mm.y() - paths0[m].insertion_H_mm.y(), 4);
      ins[model.muscles[m].name] = e;
    }
    j["insertions"] = ins;
    writeOrPrint(out, j.dump(2) + "\n");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("pulleys", "pulley and insertion positions at a gaze (active-pulley quantities)", &runPulleys);
}  // namespace strabo::cli
