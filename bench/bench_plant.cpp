// Plant and static-solver timings. Report with:
//   build/bench/strabo_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <cmath>

#include "clinic/clinic.hpp"
#include "control/dynamic.hpp"
#include "control/fixation.hpp"
#include "control/generator.hpp"
#include "control/saccade.hpp"
#include "model/urdf.hpp"
#include "plant/equilibrium.hpp"
#include "plant/plant.hpp"
#include "pulleys/pulley_hypothesis.hpp"

using namespace strabo;

namespace {
const Model& model() {
  static const Model m =
      readModel(std::string(STRABO_SOURCE_DIR) + "/models/normal_idealized.urdf");
  return m;
}
std::vector<double> abduction20() {
  static const std::vector<double> a = [] {
    const OrbitMechanics mech(model());
    FixationTarget t;
    t.horizontal_deg = 20;
    return solveFixation(mech, t).strand_innervation;
  }();
  return a;
}
}  // namespace

namespace {
/// Per-step QP solver configurations: 0 Ipopt as before (fresh problem, cold start, stock
/// options, MUMPS), 1 + re-used problem, 2 + warm start, 3 + tuned options (MUMPS), 4 active
/// set, 5 the default (perStepQpOptions: as 3 with the dense KKT solver instead of MUMPS and
/// warm-start pushes of 1e-10), 6 as 5 with Ipopt's warm-start pushes (1e-3; the default before).
QpSolverOptions qpConfig(int k) {
  QpSolverOptions o;
  if (k == 5) return perStepQpOptions();
  o.method = k == 4 ? QpMethod::ActiveSet : QpMethod::Ipopt;
  o.reuse_problem = k >= 1;
  o.warm_start = k >= 2;
  o.tuned_options = k >= 3;
  o.dense_kkt = k == 6;
  return o;
}
const char* qpConfigName(int k) {
  static const char* names[] = {"ipopt_fresh",         "ipopt_reuse", "ipopt_reuse_warm",
                                "ipopt_tuned_mumps",   "active_set",  "ipopt_default_dense",
                                "ipopt_dense_push1e-3"};
  return names[k];
}
/// QP solves per control step and Ipopt iterations per solve of a controlled run.
void controllerCounters(benchmark::State& state, const ControllerStats& c, std::size_t samples) {
  const double steps = static_cast<double>(samples > 1 ? samples - 1 : 1);
  state.counters["qp_per_step"] = static_cast<double>(c.solves) / steps;
  state.counters["iter_per_qp"] =
      c.solves ? static_cast<double>(c.iterations) / static_cast<double>(c.solves) : 0.0;
}
}  // namespace

namespace {
/// A mid-saccade state for the evaluation benchmarks: 12° abduction, moving at 300°/s.
struct MovingState {
  OrbitPose pose;
  OrbitRates rates;
  std::vector<double> a;
};
MovingState movingState(const OrbitMechanics& mech) {
  MovingState s;
  s.a = mech.model().tonicInnervation();
  s.pose = mech.staticPose(listingQuaternion(12, 0, mech.model().eye), s.a);
  s.rates.w_HG_H = Eigen::Vector3d(0, 0, 5.2);
  s.rates.pulley_v_mm_s.assign(mech.model().pulleys.size(), 0.0);
  return s;
}
const Model& physiologicalModel();
}  // namespace

/// One evaluation of every force element (the dynamics' inner loop), a fresh result each call.
static void BM_Evaluate(benchmark::State& state) {
  const OrbitMechanics mech(state.range(0) ? physiologicalModel() : model());
  const MovingState s = movingState(mech);
  for (auto _ : state) benchmark::DoNotOptimize(mech.evaluate(s.pose, s.rates, s.a));
}
BENCHMARK(BM_Evaluate)->Arg(0)->Arg(1)->ArgName("physiological")->Unit(benchmark::kMicrosecond);

/// The same into one reused OrbitEvaluation (the workspace): no allocation after the first call.
static void BM_EvaluateReused(benchmark::State& state) {
  const OrbitMechanics mech(state.range(0) ? physiologicalModel() : model());
  const MovingState s = movingState(mech);
  OrbitEvaluation ev;
  for (auto _ : state) {
    mech.evaluate(s.pose, s.rates, s.a, EvaluationOptions{}, ev);
    benchmark::DoNotOptimize(ev.globe_torque_H_mNmm.data());
  }
}
BENCHMARK(BM_EvaluateReused)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("physiological")
    ->Unit(benchmark::kMicrosecond);

/// Forward dynamics as BM_ForwardDynamicsStep20deg, in one PlantData reused across runs.
static void BM_ForwardDynamicsStep20degReusedData(benchmark::State& state) {
  const Plant plant(model());
  PlantData data(plant);
  const ConstantInnervation src(abduction20());
  PlantState s0;
  s0.pose.pulley_s_mm = plant.mechanics().equilibratePulleys(s0.pose.q_HG);
  s0.rates.pulley_v_mm_s.assign(4, 0.0);
  SimulationOptions opt;
  opt.sample_interval_s = 1e-3;
  const double T = 0.5;
  for (auto _ : state) benchmark::DoNotOptimize(plant.simulate(src, s0, T, opt, data));
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(T * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ForwardDynamicsStep20degReusedData)->Unit(benchmark::kMillisecond);

/// The torque map of the per-step controller at a moving state.
static void BM_TorqueAffine(benchmark::State& state) {
  const OrbitMechanics mech(state.range(0) ? physiologicalModel() : model());
  const MovingState s = movingState(mech);
  Eigen::MatrixXd A;
  Eigen::Vector3d b;
  for (auto _ : state) {
    mech.torqueAffine(s.pose, s.rates, EvaluationOptions{}, A, b, &s.a);
    benchmark::DoNotOptimize(A.data());
  }
}
BENCHMARK(BM_TorqueAffine)->Arg(0)->Arg(1)->ArgName("physiological")->Unit(benchmark::kMicrosecond);

/// One linearisation of the controller's torque model at a moving state: the torque map A, b
/// and the damping matrix D = ∂τ/∂ω. First arg: D 0 by three forward
/// differences of the torque map (the controller before), 1 closed form
/// (OrbitMechanics::torqueRateJacobian, the controller now). Second arg: physiological pulleys.
static void BM_DampingMatrix(benchmark::State& state) {
  const OrbitMechanics mech(state.range(1) ? physiologicalModel() : model());
  const MovingState s = movingState(mech);
  Eigen::MatrixXd A, Aj;
  Eigen::Vector3d b, bj;
  const Eigen::VectorXd a =
      Eigen::Map<const Eigen::VectorXd>(s.a.data(), static_cast<Eigen::Index>(s.a.size()));
  for (auto _ : state) {
    Eigen::Matrix3d D;
    if (state.range(0)) {
      mech.torqueAffine(s.pose, s.rates, EvaluationOptions{}, A, b, &s.a);
      D = mech.torqueRateJacobian(s.pose, s.rates, EvaluationOptions{}, s.a);
    } else {
      mech.torqueAffine(s.pose, s.rates, EvaluationOptions{}, A, b, &s.a);
      const Eigen::Vector3d t0 = A * a + b;
      for (int j = 0; j < 3; ++j) {
        OrbitRates r = s.rates;
        r.w_HG_H[j] += 1e-3;
        mech.torqueAffine(s.pose, r, EvaluationOptions{}, Aj, bj, &s.a);
        D.col(j) = (Aj * a + bj - t0) / 1e-3;
      }
    }
    benchmark::DoNotOptimize(D.data());
  }
}
BENCHMARK(BM_DampingMatrix)
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Args({1, 1})
    ->ArgNames({"closed_form", "physiological"})
    ->Unit(benchmark::kMicrosecond);

/// The rings' geometric balance at a gaze (the static solvers call it at every pose).
static void BM_EquilibratePulleys(benchmark::State& state) {
  const OrbitMechanics mech(model());
  const auto q = listingQuaternion(15, -10, EyeSide::Right);
  for (auto _ : state) benchmark::DoNotOptimize(mech.equilibratePulleys(q));
}
BENCHMARK(BM_EquilibratePulleys)->Unit(benchmark::kMicrosecond);

static void BM_ForwardEquilibrium(benchmark::State& state) {
  const OrbitMechanics mech(model());
  const auto a = abduction20();
  for (auto _ : state) benchmark::DoNotOptimize(solveEquilibrium(mech, a));
}
BENCHMARK(BM_ForwardEquilibrium)->Unit(benchmark::kMillisecond);

static void BM_StaticFixation(benchmark::State& state) {
  const OrbitMechanics mech(model());
  FixationTarget t;
  t.horizontal_deg = 15;
  t.vertical_deg = -10;
  for (auto _ : state) benchmark::DoNotOptimize(solveFixation(mech, t));
}
BENCHMARK(BM_StaticFixation)->Unit(benchmark::kMillisecond);

static void BM_FixationGrid3x3(benchmark::State& state) {
  const OrbitMechanics mech(model());
  for (auto _ : state)
    for (double h : {-20.0, 0.0, 20.0})
      for (double v : {-20.0, 0.0, 20.0}) {
        FixationTarget t;
        t.horizontal_deg = h;
        t.vertical_deg = v;
        benchmark::DoNotOptimize(solveFixation(mech, t));
      }
}
BENCHMARK(BM_FixationGrid3x3)->Unit(benchmark::kMillisecond);

/// Forward dynamics of a step from the tonic innervation to the 20°-abduction set: 0.5 s of
/// simulated time at accuracy 1e-6. Counter: simulated seconds per wall second.
static void BM_ForwardDynamicsStep20deg(benchmark::State& state) {
  const Plant plant(model());
  const ConstantInnervation src(abduction20());
  PlantState s0;
  s0.pose.pulley_s_mm = plant.mechanics().equilibratePulleys(s0.pose.q_HG);
  s0.rates.pulley_v_mm_s.assign(4, 0.0);
  SimulationOptions opt;
  opt.sample_interval_s = 1e-3;
  const double T = 0.5;
  long steps = 0;
  for (auto _ : state) steps = plant.simulate(src, s0, T, opt).integrator_steps;
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(T * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["steps"] = static_cast<double>(steps);
}
BENCHMARK(BM_ForwardDynamicsStep20deg)->Unit(benchmark::kMillisecond);

/// One per-step QP of the dynamic inverse (affine torque map, damping by finite differences,
/// Ipopt solve warm-started), mid-saccade state.
static void BM_DynamicQpStep(benchmark::State& state) {
  const OrbitMechanics mech(model());
  const SaccadeTrajectory traj(Eigen::Quaterniond::Identity(),
                               listingQuaternion(20, 0, EyeSide::Right), 0.0, 0.08);
  DynamicOptions dopt;
  dopt.qp = qpConfig(static_cast<int>(state.range(0)));
  InnervationController ctl(mech, traj, dopt);
  state.SetLabel(qpConfigName(static_cast<int>(state.range(0))));
  PlantState s;
  s.t_s = 0.04;
  s.pose.q_HG = traj.orientation(0.04);
  s.pose.pulley_s_mm = mech.equilibratePulleys(s.pose.q_HG);
  s.rates.w_HG_H = traj.at(0.04).w;
  s.rates.pulley_v_mm_s.assign(4, 0.0);
  std::vector<double> a;
  for (auto _ : state) ctl(s, a);
}
BENCHMARK(BM_DynamicQpStep)->DenseRange(0, 6)->Unit(benchmark::kMillisecond);

namespace {
/// Times the 20° abducting saccade from primary position on `plant` under `opt`, labelled with
/// the QP configuration (arg 0). Counters: simulated seconds per wall second (>= 1: faster than
/// real time; Google Benchmark reports rates per CPU second with the default timer), QP solves
/// per control step, Ipopt iterations per QP (active set: constraints added or dropped).
void saccade20(benchmark::State& state, const Plant& plant, const SaccadeOptions& opt) {
  double T = 0;
  ControllerStats c;
  std::size_t samples = 0;
  for (auto _ : state) {
    const SaccadeRun r = runSaccade(plant, 0, 0, 20, 0, opt);
    T = r.samples.back().t_s - r.samples.front().t_s;
    c = r.controller;
    samples = r.samples.size();
  }
  state.SetLabel(qpConfigName(static_cast<int>(state.range(0))));
  state.counters["x_real_time"] =
      benchmark::Counter(T * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  controllerCounters(state, c, samples);
}
}  // namespace

/// A 20° saccade, inverse control + forward dynamics (0.02 s fixation, 0.08 s movement,
/// 0.25 s settling = 346 control steps). Arg: the QP configuration (qpConfig).
static void BM_Saccade20deg(benchmark::State& state) {
  const Plant plant(model());
  SaccadeOptions opt;
  opt.control.qp = qpConfig(static_cast<int>(state.range(0)));
  saccade20(state, plant, opt);
}
BENCHMARK(BM_Saccade20deg)->DenseRange(0, 6)->Unit(benchmark::kMillisecond);

/// The same 20° saccade (idealized) at integrator accuracy 10^-arg1 (RK-Merson; the commands'
/// default is 1e-6, `strabo saccade --accuracy`). Arg 0: the QP configuration as above.
static void BM_Saccade20degAccuracy(benchmark::State& state) {
  const Plant plant(model());
  SaccadeOptions opt;
  opt.control.qp = qpConfig(static_cast<int>(state.range(0)));
  opt.accuracy = std::pow(10.0, -static_cast<double>(state.range(1)));
  saccade20(state, plant, opt);
}
BENCHMARK(BM_Saccade20degAccuracy)
    ->Args({4, 6})
    ->Args({4, 4})
    ->Args({5, 6})
    ->Args({5, 4})
    ->Unit(benchmark::kMillisecond);

namespace {
/// Both eyes of `base`, the right one with a complete SO palsy (the charts benchmarked here).
clinic::BinocularSetup rightSoPalsy(const Model& base) {
  clinic::BinocularSetup s;
  s.right_normal = modelForEye(base, EyeSide::Right);
  s.left_normal = modelForEye(base, EyeSide::Left);
  s.right = clinic::applyPalsy(s.right_normal, clinic::Palsy{"SO", 0.0});
  s.left = s.left_normal;
  return s;
}
/// The 3×3 gazes over ±20° with the left eye fixing, each solved on its own. Arg 0: the
/// fixations' QP solver (0 Ipopt, 1 the exact active set).
void hessNineGazes(benchmark::State& state, const Model& base) {
  const clinic::BinocularSetup s = rightSoPalsy(base);
  clinic::DeviationOptions o;
  o.qp.method = state.range(0) ? QpMethod::ActiveSet : QpMethod::Ipopt;
  state.SetLabel(qpMethodName(o.qp.method));
  for (auto _ : state)
    for (double r : {-20.0, 0.0, 20.0})
      for (double u : {-20.0, 0.0, 20.0})
        benchmark::DoNotOptimize(clinic::deviationAt(s, EyeSide::Left, r, u, o));
}
}  // namespace

/// A 9-gaze Hess chart (right SO palsy, left eye fixing), one core: 9 independent gazes.
/// Arg: the fixations' QP solver, 0 Ipopt, 1 the exact active set (the clinic's default).
static void BM_Hess3x3(benchmark::State& state) { hessNineGazes(state, model()); }
BENCHMARK(BM_Hess3x3)->Arg(0)->Arg(1)->ArgName("active_set")->Unit(benchmark::kMillisecond);

/// The whole 3×3 chart as `strabo hess` computes it: both fields (18 gazes), each point
/// warm-started from its solved neighbour (clinic::hessField). Arg as BM_Hess3x3; second arg 1:
/// physiological pulleys.
static void BM_HessChartBothFields(benchmark::State& state);
namespace {
const Model& physiologicalModel() {
  static const Model m =
      readModel(std::string(STRABO_SOURCE_DIR) + "/models/normal_physiological.urdf");
  return m;
}
}  // namespace

/// Physiological pulleys: static fixation at (20°, 10°) with 10 strand unknowns, Eq 5.5 and
/// the pulleys re-equilibrated in every linearisation.
static void BM_PhysiologicalFixation(benchmark::State& state) {
  const OrbitMechanics mech(physiologicalModel());
  FixationTarget t;
  t.horizontal_deg = 20;
  t.vertical_deg = 10;
  for (auto _ : state) benchmark::DoNotOptimize(solveFixation(mech, t));
}
BENCHMARK(BM_PhysiologicalFixation)->Unit(benchmark::kMillisecond);

/// A 20° saccade with physiological (quasi-static) pulleys. Arg: the QP configuration.
static void BM_PhysiologicalSaccade20deg(benchmark::State& state) {
  const Plant plant(physiologicalModel());
  SaccadeOptions opt;
  opt.control.qp = qpConfig(static_cast<int>(state.range(0)));
  saccade20(state, plant, opt);
}
BENCHMARK(BM_PhysiologicalSaccade20deg)
    ->Arg(0)
    ->Arg(3)
    ->Arg(4)
    ->Arg(5)
    ->Arg(6)
    ->Unit(benchmark::kMillisecond);

/// The 9-gaze SO-palsy Hess chart with physiological pulleys. Arg as BM_Hess3x3.
static void BM_PhysiologicalHess3x3(benchmark::State& state) {
  hessNineGazes(state, physiologicalModel());
}
BENCHMARK(BM_PhysiologicalHess3x3)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("active_set")
    ->Unit(benchmark::kMillisecond);

static void BM_HessChartBothFields(benchmark::State& state) {
  const clinic::BinocularSetup s = rightSoPalsy(state.range(1) ? physiologicalModel() : model());
  clinic::DeviationOptions o;
  o.qp.method = state.range(0) ? QpMethod::ActiveSet : QpMethod::Ipopt;
  state.SetLabel(std::string(qpMethodName(o.qp.method)) +
                 (state.range(1) ? ", physiological" : ", idealized"));
  for (auto _ : state) {
    benchmark::DoNotOptimize(clinic::hessField(s, EyeSide::Left, 3, 20, o));
    benchmark::DoNotOptimize(clinic::hessField(s, EyeSide::Right, 3, 20, o));
  }
}
BENCHMARK(BM_HessChartBothFields)
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Args({1, 1})
    ->ArgNames({"active_set", "physiological"})
    ->Unit(benchmark::kMillisecond);

/// The generator's neural map (learnNeuralMap: 225 fixations, then the pulse table's 16
/// directions on `threads` worker threads) on the idealized model under each pulley hypothesis
/// (0 fixed, 1 idealized, 2 physiological). Process CPU (every thread's) and wall time: on a
/// shared machine the wall time says how much the second thread bought only when the other
/// core was free.
static void BM_LearnNeuralMap(benchmark::State& state) {
  const auto h = static_cast<PulleyHypothesis>(state.range(0));
  const Plant plant(applyPulleyHypothesis(model(), h));
  const int threads = static_cast<int>(state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(learnNeuralMap(plant, threads).tau_s);
}
BENCHMARK(BM_LearnNeuralMap)
    ->ArgsProduct({{0, 1, 2}, {1, 2}})
    ->ArgNames({"pulleys", "threads"})
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
