#include "control/saccade.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/units.hpp"
#include "plant/equilibrium.hpp"

namespace strabo {

namespace {

/// Wei §5.4.1: the LR follows the abducens firing rate, linearly scaled so that the fixation
/// rates before and after map to the solved start and end innervations; normalised,
/// drive(t) = s(t) + (r/k)·ṡ(t) with s the desired movement's progress. We apply the same
/// normalised pulse–step to every muscle between its own start and end innervation (the
/// antagonists then receive the reciprocal pulse, as reciprocal innervation prescribes), clamped
/// to [0, 1] — a choice, stated in the README, since the dissertation specifies only the LR.
class AbducensDrive : public InnervationSource {
 public:
  AbducensDrive(const SaccadeTrajectory& traj, std::vector<double> a0, std::vector<double> a1, double r_over_k)
      : traj_(traj), a0_(std::move(a0)), a1_(std::move(a1)), rk_(r_over_k) {}
  void innervationAt(double t, std::vector<double>& a) const override {
    const double d = traj_.progress(t) + rk_ * traj_.progressRate(t);
    a.resize(a0_.size());
    for (std::size_t i = 0; i < a.size(); ++i) a[i] = std::clamp(a0_[i] + d * (a1_[i] - a0_[i]), 0.0, 1.0);
  }
  std::vector<double> breakpoints() const override { return {traj_.onset(), traj_.onset() + traj_.duration()}; }

 private:
  const SaccadeTrajectory& traj_;
  std::vector<double> a0_, a1_;
  double rk_;
};

}  // namespace

std::vector<double> sampleSpeedsDps(const std::vector<TrajectorySample>& s) {
  std::vector<double> v;
  for (const auto& x : s) v.push_back(units::radToDeg(x.w_HG_H.norm()));
  return v;
}

SaccadeMetrics measureSaccade(const Model& model, const std::vector<TrajectorySample>& s,
                              const std::vector<Eigen::Quaterniond>& desired,
                              const Eigen::Quaterniond& target, double t0, double t1) {
  SaccadeMetrics m;
  const auto v = sampleSpeedsDps(s);
  double first = -1, last = -1;
  for (std::size_t i = 0; i < s.size(); ++i) {
    m.peak_velocity_dps = std::max(m.peak_velocity_dps, v[i]);
    if (v[i] > 20.0) {
      if (first < 0) first = s[i].t_s;
      last = s[i].t_s;
    }
    const double err = angleBetweenDeg(s[i].q_HG, desired[i]);
    if (s[i].t_s >= t0 && s[i].t_s <= t1) m.max_tracking_error_deg = std::max(m.max_tracking_error_deg, err);
    if (s[i].t_s >= s.back().t_s - 0.1) m.settled_tracking_error_deg = std::max(m.settled_tracking_error_deg, err);
  }
  m.duration_s = first >= 0 ? last - first : 0.0;
  m.amplitude_deg = angleBetweenDeg(s.front().q_HG, s.back().q_HG);
  m.end_error_deg = angleBetweenDeg(s.back().q_HG, target);
  m.end_listing_torsion_deg = listingTorsionDeg(s.back().q_HG, model.eye);
  return m;
}

SaccadeRun runSaccade(const Plant& plant, double fh, double fv, double th, double tv,
                      const SaccadeOptions& opt) {
  const auto& mech = plant.mechanics();
  const auto& model = plant.model();
  SaccadeRun run;
  FixationTarget a, b;
  a.horizontal_deg = fh;
  a.vertical_deg = fv;
  b.horizontal_deg = th;
  b.vertical_deg = tv;
  const OrbitMechanics& command_mech = opt.normal_reference ? opt.normal_reference->mechanics() : mech;
  run.start = solveFixation(command_mech, a);
  run.end = solveFixation(command_mech, b);
  const double amp = angleBetweenDeg(run.start.target_q, run.end.target_q);
  if (amp < 0.05) throw Error("saccade amplitude is zero: --from and --to are the same gaze");
  run.desired_duration_s = MainSequence::durationS(amp);
  const SaccadeTrajectory traj(run.start.target_q, run.end.target_q, opt.onset_s, run.desired_duration_s);
  const double T = opt.onset_s + run.desired_duration_s + opt.settle_s;
  PlantState s0;
  s0.pose = run.start.achieved.pose;
  s0.rates.pulley_v_mm_s.assign(s0.pose.pulley_s_mm.size(), 0.0);
  SimulationOptions so;
  so.sample_interval_s = opt.control.control_interval_s;
  if (opt.drive == SaccadeDrive::Solver && opt.normal_reference) {
    // Innervation of the normal eye's inverse control, replayed (held per step) on this plant,
    // which starts where that innervation holds it.
    const Plant& ref = *opt.normal_reference;
    PlantState r0 = s0;
    InnervationController ctl(ref.mechanics(), traj, opt.control);
    const auto r = ref.simulateControlled([&](const PlantState& st, std::vector<double>& out) { ctl(st, out); },
                                          r0, T, opt.control.control_interval_s, so);
    run.controller = ctl.stats();
    std::vector<double> times;
    std::vector<std::vector<double>> values;
    for (const auto& smp : r.samples) {
      if (!times.empty()) {  // zero-order hold: step just before each new sample
        times.push_back(smp.t_s - 1e-7);
        values.push_back(values.back());
      }
      times.push_back(smp.t_s);
      values.push_back(smp.innervation);
    }
    EquilibriumOptions eo;
    eo.initial = run.start.target_q;
    s0.pose = solveEquilibrium(mech, values.front(), eo).pose;
    so.sample_interval_s = opt.control.control_interval_s;
    run.samples = plant.simulate(PiecewiseLinearInnervation(times, values), s0, T, so).samples;
  } else if (opt.drive == SaccadeDrive::Solver) {
    InnervationController ctl(mech, traj, opt.control);
    auto r = plant.simulateControlled([&](const PlantState& st, std::vector<double>& out) { ctl(st, out); },
                                      s0, T, opt.control.control_interval_s, so);
    run.samples = std::move(r.samples);
    run.controller = ctl.stats();
  } else {
    const AbducensDrive drive(traj, run.start.strand_innervation, run.end.strand_innervation,
                              opt.abducens_r / opt.abducens_k);
    run.samples = plant.simulate(drive, s0, T, so).samples;
  }
  for (const auto& smp : run.samples) run.desired.push_back(traj.orientation(smp.t_s));
  run.metrics = measureSaccade(model, run.samples, run.desired, run.end.target_q, opt.onset_s,
                               opt.onset_s + run.desired_duration_s);
  return run;
}

}  // namespace strabo
