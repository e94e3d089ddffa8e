// strabo info: what a model contains, in primary position.
#include <iostream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "control/fixation.hpp"
#include "core/io.hpp"
#include "core/json.hpp"
#include "core/units.hpp"
#include "model/urdf.hpp"
#include "plant/equilibrium.hpp"
#include "results/results.hpp"

namespace strabo::cli {
namespace {

int runInfo(int argc, char** argv) {
  CLI::App app("Describe a model: muscles, strands, primary-position lengths, moment arms, "
               "tonic innervations, pulleys and the globe.",
               "strabo info");
  ModelArgs margs;
  std::string out;
  addModelArgs(app, margs);
  app.add_option("--out", out, "write the JSON here instead of standard output");
  app.footer("Example:\n  strabo info models/normal_idealized.urdf --eye left --out info.json");
  return runApp(app, argc, argv, [&] {
    const Model model = loadModel(margs);
    const OrbitMechanics mech(model);
    OrbitPose pose;
    pose.pulley_s_mm = mech.equilibratePulleys(Eigen::Quaterniond::Identity());
    const auto tonic = model.tonicInnervation();
    const OrbitEvaluation ev = staticEvaluation(mech, pose, tonic);
    const auto on = muscleOnDirections(mech);
    Json j;
    j["model"] = model.name;
    j["file"] = margs.path;
    j["eye"] = eyeSideName(model.eye);
    j["format_version"] = model.format_version;
    Json g;
    g["radius_mm"] = model.globe.radius_mm;
    g["mass_g"] = model.globe.mass_kg * 1e3;
    g["restraint_stiffness_gf_per_deg"] =
        roundTo(restraintGfPerDeg(model.globe.restraint.stiffness_mNmm_per_rad, model.globe.radius_mm), 6);
    g["restraint_time_constant_s"] = roundTo(
        model.globe.restraint.damping_mNmms_per_rad / model.globe.restraint.stiffness_mNmm_per_rad, 6);
    j["globe"] = g;
    Json ms = Json::object();
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      const auto& mu = model.muscles[m];
      const auto& st = ev.muscles[m];
      Json e;
      Json strands = Json::array();
      for (const auto& s : mu.strands) {
        Json sj;
        sj["name"] = s.name.empty() ? mu.name : mu.name + "_" + s.name;
        sj["area_fraction"] = s.area_fraction;
        sj["radius_mm"] = roundTo(std::sqrt(s.area_fraction * mu.cross_section_mm2 / M_PI), 4);
        sj["tonic_innervation"] = s.tonic_innervation;
        strands.push_back(sj);
      }
      e["strands"] = strands;
      e["relaxed_length_mm"] = mu.relaxed_length_mm;
      e["tendon_length_mm"] = mu.tendon_length_mm;
      e["cross_section_mm2"] = mu.cross_section_mm2;
      e["max_force_gf"] = roundTo(units::milliNewtonToGf(mu.max_force_mN), 4);
      e["primary_path_length_mm"] = roundTo(st.path_length_mm, 4);
      e["primary_muscle_length_mm"] = roundTo(st.muscle_length_mm, 4);
      e["primary_strain"] = roundTo(st.strain, 5);
      e["primary_force_gf"] = roundTo(units::milliNewtonToGf(st.tension_mN), 4);
      const Eigen::Vector3d arm = st.wrap.tangent_point.cross(st.wrap.pull_direction);
      e["moment_arm_mm"] = vec3Json(arm);
      e["moment_arm_magnitude_mm"] = roundTo(arm.norm(), 4);
      e["contact_arc_mm"] = roundTo(st.wrap.arc_angle_rad * model.globe.radius_mm, 4);
      e["on_direction"] = {{"horizontal", roundTo(on[m].x(), 4)}, {"vertical", roundTo(on[m].y(), 4)}};
      ms[mu.name] = e;
    }
    j["muscles"] = ms;
    Json ps = Json::object();
    for (const auto& p : model.pulleys) {
      Json e;
      e["kind"] = p.kind == PulleyKind::Idealized ? "idealized" : "fixed";
      e["position_mm"] = vec3Json(p.position_mm);
      e["axis"] = vec3Json(p.axis, 6);
      ps[p.name] = e;
    }
    j["pulleys"] = ps;
    const Eigen::Vector3d tau = staticGlobeTorque(mech, Eigen::Quaterniond::Identity(), tonic);
    j["tonic_primary_residual_torque_mNmm"] = roundTo(tau.norm(), 6);
    writeOrPrint(out, j.dump(2) + "\n");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("info", "describe a model (muscles, lengths, moment arms, tonic innervation)", &runInfo);
}  // namespace strabo::cli
