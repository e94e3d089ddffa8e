#include "api/api.hpp"

#include <cmath>

#include "control/dynamic.hpp"
#include "core/error.hpp"
#include "core/input_text.hpp"
#include "core/units.hpp"
#include "model/urdf.hpp"
#include "plant/equilibrium.hpp"
#include "results/results.hpp"

namespace strabo::api {

Json infoJson(const Model& model, const std::string& file) {
  const OrbitMechanics mech(model);
  OrbitPose pose;
  pose.pulley_s_mm = mech.equilibratePulleys(Eigen::Quaterniond::Identity());
  const auto tonic = model.tonicInnervation();
  const OrbitEvaluation ev = staticEvaluation(mech, pose, tonic);
  const auto on = muscleOnDirections(mech);
  Json j;
  j["model"] = model.name;
  j["file"] = file;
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
  return j;
}

Json equilibriumJson(const OrbitMechanics& mech, const std::vector<double>& a) {
  const EquilibriumResult eq = solveEquilibrium(mech, a);
  Json j = stateJson(mech, eq.pose, a);
  j["solver"] = {{"residual_torque_mNmm", eq.residual_torque_mNmm}, {"iterations", eq.iterations}};
  return j;
}

FixationTarget fixationTarget(double h, double v, const std::string& torsion, const std::string& option) {
  FixationTarget t;
  t.horizontal_deg = h;
  t.vertical_deg = v;
  if (torsion == "listing") t.torsion = TorsionMode::Listing;
  else if (torsion == "free") t.torsion = TorsionMode::Free;
  else {
    char* end = nullptr;
    t.torsion_deg = std::strtod(torsion.c_str(), &end);
    if (torsion.empty() || *end != '\0' || !std::isfinite(t.torsion_deg))
      throw Error(option + ": '" + torsion + "' must be listing, free or a Fick torsion in degrees");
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

Json saccadeSummaryJson(const Model& model, const SaccadeRun& run) {
  return saccadeMetricsJson(model, run);  // results/results.hpp: the CLI's writer
}

PursuitRun runPursuit(const Plant& plant, double amplitude, double period, double cycles,
                      const std::string& axis, const std::function<void(double, double)>& progress, QpMethod qp) {
  const Model& model = plant.mechanics().model();
  if (axis != "horizontal" && axis != "vertical") throw Error("--axis must be horizontal or vertical");
  if (!(period > 0) || !(cycles > 0)) throw Error("--period and --cycles must be positive");
  const PursuitTrajectory traj(amplitude, period, axis == "horizontal", model.eye);
  const FixationResult start = solveFixation(plant.mechanics(), FixationTarget{});
  PlantState s0;
  s0.pose = start.achieved.pose;
  s0.rates.w_HG_H = traj.at(0).w;  // already moving with the target
  s0.rates.pulley_v_mm_s.assign(s0.pose.pulley_s_mm.size(), 0.0);
  DynamicOptions opt;
  opt.qp.method = qp;
  InnervationController ctl(plant.mechanics(), traj, opt);
  SimulationOptions so;
  if (progress) so.progress = progress;
  const double T = cycles * period;
  const auto r = plant.simulateControlled([&](const PlantState& st, std::vector<double>& a) { ctl(st, a); },
                                          s0, T, opt.control_interval_s, so);
  std::vector<Eigen::Quaterniond> desired;
  double worst = 0;
  for (const auto& smp : r.samples) {
    desired.push_back(traj.orientation(smp.t_s));
    worst = std::max(worst, angleBetweenDeg(smp.q_HG, desired.back()));
  }
  PursuitRun out;
  out.table = motionTable(model, r.samples, &desired);
  appendThirdsStretch(plant.mechanics(), r.samples, {"LR", "MR"}, out.table);
  Json& j = out.summary;
  j["amplitude_deg"] = amplitude;
  j["period_s"] = period;
  j["axis"] = axis;
  j["max_tracking_error_deg"] = roundTo(worst, 5);
  j["qp"] = {{"solves", ctl.stats().solves}, {"failures", ctl.stats().failures}};
  // Stretch ratios of the thirds (Wei Fig 5.9; compare Piccirelli et al. 2007).
  Json thirds = Json::object();
  for (const std::string m : {"LR", "MR"}) {
    Json mj = Json::object();
    for (const std::string part : {"posterior", "middle", "anterior"}) {
      const std::size_t c = out.table.column(m + "_" + part + "_stretch");
      double lo = 1e9, hi = -1e9;
      for (const auto& row : out.table.rows) { lo = std::min(lo, row[c]); hi = std::max(hi, row[c]); }
      mj[part] = {{"min", roundTo(lo, 5)}, {"max", roundTo(hi, 5)}};
    }
    mj["segmented"] = model.muscle(m).segment_area.size() == 3;
    thirds[m] = mj;
  }
  j["stretch_ratios"] = thirds;
  return out;
}

PiecewiseLinearInnervation innervationSeries(const Model& model, const CsvTable& t, const std::string& path) {
  const std::size_t tcol = [&] {
    try {
      return t.column("t_s");
    } catch (const Error&) {
      throw Error("'" + path + "' has no t_s column (time in seconds)");
    }
  }();
  const auto strands = model.strandNames();
  const auto tonic = model.tonicInnervation();
  // Two columns for one strand ("a_LR" and "a_LR_GL") are an error naming both.
  const std::vector<int> colOf = strandColumns(t, strands, "a_", {"t_s"}, path);
  std::vector<double> times;
  std::vector<std::vector<double>> values;
  for (const auto& row : t.rows) {
    times.push_back(row[tcol]);
    std::vector<double> a = tonic;
    for (std::size_t i = 0; i < strands.size(); ++i)
      if (colOf[i] >= 0) a[i] = row[static_cast<std::size_t>(colOf[i])];
    values.push_back(std::move(a));
  }
  if (times.empty()) throw Error("'" + path + "' has no data rows");
  try {
    return PiecewiseLinearInnervation(times, values);
  } catch (const Error& e) {
    throw Error("'" + path + "': " + e.what());
  }
}

SimulationResult simulateSeries(const Plant& plant, const PiecewiseLinearInnervation& source,
                                double duration, double accuracy, double dt, const std::string& integrator,
                                const std::function<void(double, double)>& progress) {
  const auto bps = source.breakpoints();
  const double t0 = bps.front();
  if (duration < 0) duration = bps.back() - t0;
  if (!(duration > 0)) throw Error("--duration must be positive (the CSV spans no time)");
  std::vector<double> a0;
  source.innervationAt(t0, a0);
  const EquilibriumResult eq = solveEquilibrium(plant.mechanics(), a0);
  PlantState init;
  init.t_s = t0;
  init.pose = eq.pose;
  init.rates.pulley_v_mm_s.assign(eq.pose.pulley_s_mm.size(), 0.0);
  SimulationOptions opt;
  opt.accuracy = accuracy;
  opt.sample_interval_s = dt;
  if (integrator == "cpodes") opt.integrator = IntegratorKind::CPodes;
  else if (integrator != "rk-merson") throw Error("--integrator must be rk-merson or cpodes");
  if (progress) opt.progress = progress;
  return plant.simulate(source, init, duration, opt);
}

std::vector<clinic::Deviation> hessField(const clinic::BinocularSetup& s, EyeSide fixing_eye,
                                         const HessOptions& o, const std::function<void(long)>& progress) {
  const int n = o.n;
  const double range = o.range_deg;
  std::vector<clinic::Deviation> devs;
  for (int j = n - 1; j >= 0; --j)
    for (int i = 0; i < n; ++i) {
      const double r = -range + 2 * range * i / (n - 1), u = -range + 2 * range * j / (n - 1);
      devs.push_back(clinic::deviationAt(s, fixing_eye, r, u));
      if (progress) progress(static_cast<long>(devs.size()));
    }
  return devs;
}

Json hessPointsJson(const std::vector<clinic::Deviation>& devs, EyeSide fix) {
  Json pts = Json::array();
  for (const auto& d : devs) {
    Json p;
    p["gaze"] = {{"right_deg", d.right_deg}, {"up_deg", d.up_deg}};
    Json dev;
    dev["horizontal_deg"] = roundTo(d.horizontal_deg, 4);
    dev["vertical_deg"] = roundTo(d.vertical_deg, 4);
    dev["torsion_deg"] = roundTo(d.torsion_deg, 4);
    dev["horizontal_pd"] = roundTo(units::degToPrismDioptre(d.horizontal_deg), 3);
    dev["vertical_pd"] = roundTo(units::degToPrismDioptre(d.vertical_deg), 3);
    p["deviation"] = dev;
    const EyeSide ne = fix == EyeSide::Right ? EyeSide::Left : EyeSide::Right;
    p["non_fixing"] = {{"eye", eyeSideName(ne)}, {"achieved", orientationJson(d.non_fixing_q, ne)}};
    pts.push_back(p);
  }
  return pts;
}

HessRun runHess(const Model& base, const Model& fellow_base, const HessOptions& o,
                const std::function<Model(const Model&, EyeSide)>& apply,
                const std::function<void(long)>& progress) {
  if (o.n != 3 && o.n != 5) throw Error("--grid must be 3x3 or 5x5");
  if (!(o.range_deg > 0 && o.range_deg <= 40)) throw Error("--range must be in (0, 40] degrees");
  const EyeSide affected = o.affected;
  const EyeSide other = affected == EyeSide::Right ? EyeSide::Left : EyeSide::Right;
  HessRun run;
  clinic::BinocularSetup& s = run.setup;
  if (o.hering == "literal") s.hering = clinic::HeringMode::Literal;
  else if (o.hering != "command") throw Error("--hering must be command or literal");
  s.affected = affected;
  Model aff0 = modelForEye(base, affected), fel0 = modelForEye(fellow_base, other);
  if (!o.pulleys.empty()) {
    aff0 = withPulleyHypothesis(aff0, o.pulleys);
    fel0 = withPulleyHypothesis(fel0, o.pulleys);
  }
  const Model aff = apply(aff0, affected), fel = apply(fel0, affected);
  (affected == EyeSide::Right ? s.right : s.left) = aff;
  (affected == EyeSide::Right ? s.left : s.right) = fel;
  (affected == EyeSide::Right ? s.right_normal : s.left_normal) = aff0;
  (affected == EyeSide::Right ? s.left_normal : s.right_normal) = fel0;
  if (o.fixing == "healthy") run.fixing = other;
  else if (o.fixing == "affected") run.fixing = affected;
  else run.fixing = parseEyeSide(o.fixing);
  run.points = hessField(s, run.fixing, o, progress);
  Json& j = run.json;
  j["affected_eye"] = eyeSideName(affected);
  j["fixing_eye"] = eyeSideName(run.fixing);
  j["hering"] = o.hering;
  j["grid"] = std::to_string(o.n) + "x" + std::to_string(o.n);
  j["range_deg"] = o.range_deg;
  j["points"] = hessPointsJson(run.points, run.fixing);
  return run;
}

}  // namespace strabo::api
