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
               "as far as their insertions). With physiological pulleys also the suspension, GL–OL "
               "coupling and band lengths and forces.",
               "strabo pulleys");
  ModelArgs margs;
  std::string gaze, out;
  addModelArgs(app, margs);
  addClinicalArgs(app, margs);
  app.add_option("--gaze", gaze, "H,V eye-relative Fick degrees")->required();
  app.add_option("--out", out, "result JSON (default: standard output)");
  app.footer("Examples:\n  strabo pulleys models/normal_idealized.urdf --gaze 0,24 --pulleys idealized --out p.json\n"
             "  strabo pulleys models/normal_physiological.urdf --gaze 24,0 --out p.json");
  return runApp(app, argc, argv, [&] {
    const Model model = loadModel(margs);
    const OrbitMechanics mech(model);
    const FixationResult r = solveFixation(mech, parseFixationTarget(gaze, "listing"));
    const OrbitPose p0 = mech.staticPose(Eigen::Quaterniond::Identity(), model.tonicInnervation());
    const auto paths = mech.paths(r.achieved.pose), paths0 = mech.paths(p0);
    const OrbitEvaluation ev = staticEvaluation(mech, r.achieved.pose, r.strand_innervation);
    Json j;
    j["model"] = margs.path;
    j["eye"] = eyeSideName(model.eye);
    j["achieved"] = orientationJson(r.achieved.pose.q_HG, model.eye);
    j["innervation"] = innervationJson(model, r.strand_innervation);
    Json pul = pulleysJson(mech, r.achieved.pose, &ev), pul0 = pulleysJson(mech, p0, nullptr);
    for (auto it = pul.begin(); it != pul.end(); ++it) {
      it.value()["ap_travel_mm"] =
          roundTo(it.value()["position_mm"][1].get<double>() - pul0[it.key()]["position_mm"][1].get<double>(), 4);
      // Side-slip: the displacement across the antero-posterior axis (x nasal/temporal, z up).
      Json shift = Json::array();
      for (int c : {0, 2})
        shift.push_back(roundTo(it.value()["position_mm"][c].get<double>() - pul0[it.key()]["position_mm"][c].get<double>(), 4));
      it.value()["transverse_shift_xz_mm"] = shift;
    }
    // Shift across the muscle's primary-position path at its pulley (the side-slip of Clark et
    // al. 2000 without the component along the path that antero-posterior travel brings).
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      const auto& mu = model.muscles[m];
      if (mu.via.empty() || !mu.via.front().is_pulley || !pul.contains(mu.name)) continue;
      const int i = model.pulleyIndex(mu.via.front().name);
      const Eigen::Vector3d t = (paths0[m].points_mm[2] - paths0[m].points_mm[0]).normalized();
      Eigen::Vector3d d = mech.pulleyPosition(i, r.achieved.pose) - mech.pulleyPosition(i, p0);
      d -= d.dot(t) * t;
      pul[mu.name]["across_path_shift_mm"] = vec3Json(d);
    }
    j["pulleys"] = pul;
    if (!model.elastics.empty()) {
      const Json el = elasticsJson(model, ev);
      for (const char* k : {"suspensions", "couplings", "bands"}) j[k] = el[k];
    }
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
