#include "plant/plant.hpp"

#include <Simbody.h>

#include <Eigen/LU>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace strabo {

using namespace SimTK;

PiecewiseLinearInnervation::PiecewiseLinearInnervation(std::vector<double> t,
                                                       std::vector<std::vector<double>> v)
    : times_(std::move(t)), values_(std::move(v)) {
  if (times_.empty() || times_.size() != values_.size())
    throw Error("innervation schedule needs at least one time and one row per time");
  for (std::size_t i = 0; i < times_.size(); ++i) {
    if (i > 0 && !(times_[i] > times_[i - 1]))
      throw Error("innervation schedule: times must increase strictly (row " +
                  std::to_string(i + 1) + ")");
    if (values_[i].size() != values_[0].size())
      throw Error("innervation schedule: row " + std::to_string(i + 1) +
                  " has the wrong number of values");
    for (double x : values_[i])
      if (!(x >= 0.0 && x <= 1.0))
        throw Error("innervation schedule: value " + std::to_string(x) +
                    " at t = " + std::to_string(times_[i]) + " s is outside [0, 1]");
  }
}

void PiecewiseLinearInnervation::innervationAt(double t, std::vector<double>& a) const {
  if (t <= times_.front()) {
    a = values_.front();
    return;
  }
  if (t >= times_.back()) {
    a = values_.back();
    return;
  }
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  const std::size_t j = static_cast<std::size_t>(it - times_.begin());
  const double w = (t - times_[j - 1]) / (times_[j] - times_[j - 1]);
  a.resize(values_[j].size());
  for (std::size_t k = 0; k < a.size(); ++k) a[k] = (1 - w) * values_[j - 1][k] + w * values_[j][k];
}

namespace {

Eigen::Vector3d toEigen(const Vec3& v) { return {v[0], v[1], v[2]}; }
Vec3 toSimTK(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// Everything the custom force needs during a run: the compiled model (shared, const), the
/// body indices of this data object's Simbody system, and the per-run state — the innervation
/// source and switches bound by the running call, the physiological pulleys' last balance
/// (warm start), and the evaluation workspace. Owned by one PlantData; never shared.
struct RunContext {
  const OrbitMechanics* mech = nullptr;
  MobilizedBodyIndex globe;
  std::vector<MobilizedBodyIndex> pulleys;  // invalid index for fixed pulleys
  // Resolved once after realizeTopology() (the force element runs at every stage of every
  // integrator step): the globe's handle, and each free ring's slot in the state's q and u
  // (a Slider has one of each; the layout is fixed at Model stage, which no run changes). Read
  // from the state directly, the values are those MobilizedBody::Slider::getQ/getU return.
  // Only reads go through the State directly. Debian's Simbody is built without NDEBUG and
  // strabo with it, and the two disagree on CacheEntryInfo's layout (debug-only members in
  // SimTKcommon/internal/StateImpl.h): an inline State write that invalidates cache entries
  // (State::updZ, updQ, …) compiled here would put the other layout's code into the
  // executable, which the library then calls. Writes use the library's setters (makeState).
  const MobilizedBody* globe_body = nullptr;
  std::vector<int> pulley_q, pulley_u;  // -1 where pulleys[i] is invalid
  bool quasi_static = false;            // physiological pulleys: in force balance at every instant
  std::vector<Eigen::Vector3d> node_cache;  // their last positions (warm start)
  Eigen::MatrixXd node_jacobian;            // their force Jacobian there (chord Newton)
  // Its factorisation, always updated with it (an empty node_jacobian leaves it unused).
  Eigen::FullPivLU<Eigen::MatrixXd> node_lu;
  // The last balance's inputs and velocities, where it met the Newton tolerance: a call with
  // the same orientation, angular velocity, innervation and bodies, starting from that balance
  // (node_cache), takes no Newton step and returns it again — the integrator's realisation of
  // a step's end state, the controller's read of it and the sample that follows repeat it.
  struct {
    bool valid = false;
    Eigen::Vector4d q;
    Eigen::Vector3d w;
    std::vector<double> a, s;
    std::vector<Eigen::Vector3d> vel;
  } memo;
  bool quasi_static_rings = false;  // sprung idealized rings: likewise (massless, no body)
  std::vector<double> ring_cache;   // their last places along the rod (warm start)
  // The orbital restraint's relaxation chain (RestraintChain): its n further elements'
  // displacements are 3·n auxiliary z states of the force subsystem, integrated with the
  // globe. They hold the displacement from the run's initial chain, chain_x0, so that the
  // state's z is only read here (it starts at the default state's 0; see the write note
  // above) and its derivative written (State::updZDot, a cache write that touches no cache
  // entry's bookkeeping).
  const GeneralForceSubsystem* forces = nullptr;
  std::size_t chain_n = 0;
  std::vector<Eigen::Vector3d> chain_x0;
  const InnervationSource* source = nullptr;
  EvaluationOptions options;
  // Workspace of the force element (reused: the dynamics' hot path does not allocate).
  OrbitPose pose;
  OrbitRates rates;
  std::vector<double> a;
  OrbitEvaluation ev;
};

void readBodies(const SimbodyMatterSubsystem& matter, const RunContext& c, const State& s,
                OrbitPose& pose, OrbitRates* rates);

/// The pose and rates of a state: the globe and free ring pulleys from Simbody's bodies; the
/// physiological pulleys and the sprung rings, which are massless and in force balance at
/// every instant, solved for the state's time and innervation (their velocities by the
/// implicit function theorem).
void readPose(const SimbodyMatterSubsystem& matter, RunContext& c, const State& s, OrbitPose& pose,
              OrbitRates* rates) {
  readBodies(matter, c, s, pose, rates);
  if (!c.quasi_static && !c.quasi_static_rings) return;
  if (c.quasi_static_rings)
    for (int i : c.mech->sprungRings()) {
      const auto k = static_cast<std::size_t>(i);
      if (k < c.ring_cache.size()) pose.pulley_s_mm[k] = c.ring_cache[k];
    }
  std::vector<double>& a = c.a;
  c.source->innervationAt(s.getTime(), a);
  pose.pulley_d_mm = c.node_cache;
  // Before a controller has set any innervation the pulleys stay where the initial state put them.
  if (static_cast<int>(a.size()) != c.mech->strandCount()) return;
  OrbitRates r = rates ? *rates : OrbitRates{};
  auto& memo = c.memo;
  const bool repeat = c.quasi_static && !c.quasi_static_rings && memo.valid &&
                      memo.q == pose.q_HG.coeffs() && memo.w == r.w_HG_H && memo.a == a &&
                      memo.s == pose.pulley_s_mm;
  if (repeat) {
    r.pulley_vel_mm_s = memo.vel;  // pose.pulley_d_mm is node_cache, the balance itself
  } else {
    memo.valid = false;
    if (c.quasi_static) {
      const bool balanced = c.mech->quasiStaticPulleys(pose, r, a, &c.node_jacobian, &c.node_lu);
      if (balanced && !c.quasi_static_rings) {
        memo.q = pose.q_HG.coeffs();
        memo.w = r.w_HG_H;
        memo.a = a;
        memo.s = pose.pulley_s_mm;
        memo.vel = r.pulley_vel_mm_s;
        memo.valid = true;
      }
    }
  }
  if (c.quasi_static_rings) c.mech->quasiStaticRings(pose, r, a);
  if (rates) *rates = r;
  c.node_cache = pose.pulley_d_mm;
  c.ring_cache = pose.pulley_s_mm;
}

void readBodies(const SimbodyMatterSubsystem& matter, const RunContext& c, const State& s,
                OrbitPose& pose, OrbitRates* rates) {
  const MobilizedBody& g = *c.globe_body;
  const Rotation& R = g.getBodyRotation(s);
  const Quaternion q = R.convertRotationToQuaternion();
  pose.q_HG = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  pose.pulley_s_mm.assign(c.pulleys.size(), 0.0);
  pose.pulley_d_mm.clear();  // a reused workspace starts as a fresh pose would
  if (rates) {
    rates->w_HG_H = toEigen(g.getBodyAngularVelocity(s));
    rates->pulley_v_mm_s.assign(c.pulleys.size(), 0.0);
    rates->pulley_vel_mm_s.clear();
  }
  if (c.chain_n > 0) {
    const Vector& z = c.forces->getZ(s);
    pose.restraint_chain_rad.resize(c.chain_n);
    for (std::size_t i = 0; i < c.chain_n; ++i) {
      const int j = static_cast<int>(3 * i);
      pose.restraint_chain_rad[i] = c.chain_x0[i] + Eigen::Vector3d(z[j], z[j + 1], z[j + 2]);
    }
  } else {
    pose.restraint_chain_rad.clear();
  }
  if (c.pulleys.empty()) return;
  const Vector& qs = matter.getQ(s);  // the matter subsystem's q and u, as the Slider reads them
  const Vector& us = matter.getU(s);
  for (std::size_t i = 0; i < c.pulleys.size(); ++i) {
    if (c.pulley_q[i] < 0) continue;
    pose.pulley_s_mm[i] = qs[c.pulley_q[i]];
    if (rates) rates->pulley_v_mm_s[i] = us[c.pulley_u[i]];
  }
}

class OrbitForce : public Force::Custom::Implementation {
 public:
  OrbitForce(const SimbodyMatterSubsystem& matter, RunContext& ctx) : matter_(matter), ctx_(ctx) {}

  void realizeTopology(State& s) const override {
    if (ctx_.chain_n > 0)
      ctx_.forces->allocateZ(s, Vector(static_cast<int>(3 * ctx_.chain_n), 0.0));
  }

  void calcForce(const State& s, Vector_<SpatialVec>& bodyForces, Vector_<Vec3>&,
                 Vector&) const override {
    RunContext& c = ctx_;
    readPose(matter_, c, s, c.pose, &c.rates);
    c.source->innervationAt(s.getTime(), c.a);
    EvaluationOptions o = c.options;
    o.potential_energy = false;  // not needed for the forces
    c.mech->evaluate(c.pose, c.rates, c.a, o, c.ev);
    c.globe_body->applyBodyTorque(s, toSimTK(c.ev.globe_torque_H_mNmm), bodyForces);
    // Each ring's force acts at its body origin: MobilizedBody::applyForceToBodyPoint at station
    // 0 adds the force and a zero moment, (R·0)×F, to the body's spatial force; adding the force
    // alone is that computation without the body-rotation look-up.
    for (std::size_t i = 0; i < c.pulleys.size(); ++i) {
      if (!c.pulleys[i].isValid()) continue;
      bodyForces[c.pulleys[i]][1] += toSimTK(c.ev.pulley_force_H_mN[i]);
    }
    if (c.chain_n > 0) {
      Vector& zdot = c.forces->updZDot(s);
      for (std::size_t i = 0; i < c.chain_n; ++i)
        for (int k = 0; k < 3; ++k)
          zdot[static_cast<int>(3 * i) + k] = c.ev.restraint_chain_rate_rad_s[i][k];
    }
  }

  Real calcPotentialEnergy(const State& s) const override {
    RunContext& c = ctx_;
    OrbitPose pose;
    OrbitRates rates;
    readPose(matter_, c, s, pose, &rates);
    c.source->innervationAt(s.getTime(), c.a);
    return c.mech
        ->evaluate(pose,
                   OrbitRates{Eigen::Vector3d::Zero(), rates.pulley_v_mm_s, rates.pulley_vel_mm_s},
                   c.a, c.options)
        .potential_energy_uJ;
  }

 private:
  const SimbodyMatterSubsystem& matter_;
  RunContext& ctx_;
};

}  // namespace

/// The compiled model: immutable after construction, shared by every run and thread.
struct Plant::Impl {
  explicit Impl(const Model& m) : mech((validateModel(m), m)) {}
  OrbitMechanics mech;
};

/// One run's Simbody system and state: the globe a Ball, each idealized pulley a Slider, one
/// Force::Custom element over the RunContext. Built from the Plant's compiled model.
struct PlantData::Impl {
  explicit Impl(const Plant::Impl& plant)
      : owner(&plant), system(), matter(system), forces(system) {
    const Model& m = plant.mech.model();
    // Gravity is not modelled: the globe is supported at its centre by the orbital fat, and its
    // weight (0.07 N) acts through the rotation centre.
    const double R = m.globe.radius_mm;
    Body::Rigid globeBody(MassProperties(m.globe.mass_kg, Vec3(0), Inertia(m.globe.inertia_kgmm2)));
    globeBody.addDecoration(Transform(), DecorativeSphere(R));
    MobilizedBody::Ball globe(matter.Ground(), Transform(), globeBody, Transform());
    ctx.mech = &plant.mech;
    ctx.globe = globe.getMobilizedBodyIndex();
    ctx.forces = &forces;
    ctx.chain_n = plant.mech.restraintChain().size();
    for (const auto& p : m.pulleys) {
      if (p.kind == PulleyKind::Physiological) {
        // Massless, in force balance at every instant (see readPose): the pulley's own
        // dynamics (a point mass between stiff suspensions and the globe contact) would make
        // the system too stiff to integrate, and the per-step controller assumes balance.
        ctx.quasi_static = true;
        ctx.pulleys.push_back(MobilizedBodyIndex());
        continue;
      }
      if (p.kind != PulleyKind::Idealized) {
        ctx.pulleys.push_back(MobilizedBodyIndex());
        continue;
      }
      if (p.stiffness_mN_per_mm > 0) {
        // A sprung ring is massless and in axial balance at every instant (see readPose): a
        // 1 mg body on a 10-20 gf/mm spring is a ~2 kHz mode that would set the explicit
        // integrator's step, while its inertia changes nothing the plant is used for.
        ctx.quasi_static_rings = true;
        ctx.pulleys.push_back(MobilizedBodyIndex());
        continue;
      }
      Body::Rigid pb(MassProperties(p.mass_kg, Vec3(0), Inertia(p.mass_kg * 1e-2)));
      // Slider translates along its F frame's x axis: align x with the pulley axis.
      const Rotation R_GF(UnitVec3(toSimTK(p.axis)), XAxis);
      MobilizedBody::Slider slider(matter.Ground(), Transform(R_GF, toSimTK(p.position_mm)), pb,
                                   Transform(R_GF));
      ctx.pulleys.push_back(slider.getMobilizedBodyIndex());
    }
    Force::Custom(forces, new OrbitForce(matter, ctx));
    system.realizeTopology();
    ctx.globe_body = &matter.getMobilizedBody(ctx.globe);
    State layout = system.getDefaultState();
    system.realizeModel(layout);
    for (const MobilizedBodyIndex ix : ctx.pulleys) {
      ctx.pulley_q.push_back(ix.isValid() ? int(matter.getMobilizedBody(ix).getFirstQIndex(layout))
                                          : -1);
      ctx.pulley_u.push_back(ix.isValid() ? int(matter.getMobilizedBody(ix).getFirstUIndex(layout))
                                          : -1);
    }
  }

  State makeState(const PlantState& ps) {
    ctx.node_cache = ps.pose.pulley_d_mm;
    ctx.ring_cache = ps.pose.pulley_s_mm;
    ctx.node_jacobian.resize(0, 0);
    ctx.memo.valid = false;
    if (ctx.chain_n > 0)
      ctx.chain_x0 =
          ps.pose.restraint_chain_rad.size() == ctx.chain_n
              ? ps.pose.restraint_chain_rad
              : ctx.mech->restraintChain().atRest(quaternionToRotationVector(ps.pose.q_HG));
    State s = system.getDefaultState();
    s.setTime(ps.t_s);
    const MobilizedBody& g = matter.getMobilizedBody(ctx.globe);
    const Eigen::Quaterniond q = ps.pose.q_HG.normalized();
    g.setQToFitRotation(s, Rotation(Quaternion(q.w(), q.x(), q.y(), q.z())));
    g.setUToFitAngularVelocity(s, toSimTK(ps.rates.w_HG_H));
    for (std::size_t i = 0; i < ctx.pulleys.size(); ++i) {
      if (!ctx.pulleys[i].isValid()) continue;
      const MobilizedBody& sl = matter.getMobilizedBody(ctx.pulleys[i]);
      if (i < ps.pose.pulley_s_mm.size()) sl.setOneQ(s, 0, ps.pose.pulley_s_mm[i]);
      if (i < ps.rates.pulley_v_mm_s.size()) sl.setOneU(s, 0, ps.rates.pulley_v_mm_s[i]);
    }
    return s;
  }

  /// Binds the innervation source and force switches and returns the realized initial state.
  State prepare(const InnervationSource& source, const PlantState& initial,
                const EvaluationOptions& forces_opt) {
    ctx.source = &source;
    ctx.options = forces_opt;
    State s = makeState(initial);
    system.realizeModel(s);
    system.realize(s, Stage::Velocity);
    return s;
  }

  std::unique_ptr<Integrator> makeIntegrator(const SimulationOptions& opt) const {
    std::unique_ptr<Integrator> integ;
    switch (opt.integrator) {
      case IntegratorKind::CPodes:
        integ = std::make_unique<CPodesIntegrator>(system, CPodes::BDF, CPodes::Newton);
        break;
      case IntegratorKind::RungeKutta3:
        integ = std::make_unique<RungeKutta3Integrator>(system);
        break;
      case IntegratorKind::SemiExplicitEuler2:
        integ = std::make_unique<SemiExplicitEuler2Integrator>(system);
        break;
      case IntegratorKind::RungeKuttaMerson:
      default:
        integ = std::make_unique<RungeKuttaMersonIntegrator>(system);
        break;
    }
    integ->setAccuracy(opt.accuracy);
    integ->setReturnEveryInternalStep(false);
    return integ;
  }

  TrajectorySample sample(const State& s) {
    TrajectorySample out;
    OrbitPose pose;
    OrbitRates rates;
    readPose(matter, ctx, s, pose, &rates);
    out.t_s = s.getTime();
    out.q_HG = pose.q_HG;
    out.w_HG_H = rates.w_HG_H;
    out.pulley_s_mm = pose.pulley_s_mm;
    out.pulley_v_mm_s = rates.pulley_v_mm_s;
    out.pulley_d_mm = pose.pulley_d_mm;
    out.restraint_chain_rad = pose.restraint_chain_rad;
    ctx.source->innervationAt(out.t_s, out.innervation);
    return out;
  }

  const Plant::Impl* owner;
  MultibodySystem system;
  SimbodyMatterSubsystem matter;
  GeneralForceSubsystem forces;
  RunContext ctx;
};

namespace {
/// Unbinds the run's innervation source however the run ends (return or exception).
struct Binding {
  explicit Binding(RunContext& c) : ctx(c) {}
  ~Binding() { ctx.source = nullptr; }
  RunContext& ctx;
};
}  // namespace

const char* integratorName(IntegratorKind kind) {
  switch (kind) {
    case IntegratorKind::CPodes:
      return "CPodes";
    case IntegratorKind::RungeKutta3:
      return "RK3";
    case IntegratorKind::SemiExplicitEuler2:
      return "semi-explicit Euler 2";
    case IntegratorKind::RungeKuttaMerson:
    default:
      return "RK-Merson";
  }
}

PlantData::PlantData(const Plant& plant) : impl_(std::make_unique<Impl>(*plant.impl_)) {}
PlantData::~PlantData() = default;
PlantData::PlantData(PlantData&&) noexcept = default;
PlantData& PlantData::operator=(PlantData&&) noexcept = default;

Plant::Plant(const Model& model) : impl_(std::make_unique<Impl>(model)) {}
Plant::~Plant() = default;

const Model& Plant::model() const { return impl_->mech.model(); }
const OrbitMechanics& Plant::mechanics() const { return impl_->mech; }

PlantData::Impl& Plant::dataFor(PlantData& data) const {
  if (!data.impl_ || data.impl_->owner != impl_.get())
    throw Error("internal: a PlantData is used with a Plant it was not made for");
  return *data.impl_;
}

SimulationResult Plant::simulate(const InnervationSource& source, const PlantState& initial,
                                 double duration, const SimulationOptions& opt) const {
  PlantData data(*this);
  return simulate(source, initial, duration, opt, data);
}

SimulationResult Plant::simulate(const InnervationSource& source, const PlantState& initial,
                                 double duration, const SimulationOptions& opt,
                                 PlantData& data) const {
  if (!(duration > 0)) throw Error("simulation duration must be positive");
  if (!(opt.sample_interval_s > 0)) throw Error("sample interval must be positive");
  auto& I = dataFor(data);
  const Binding bound(I.ctx);
  State s = I.prepare(source, initial, opt.forces);
  const auto integ = I.makeIntegrator(opt);
  integ->setAllowInterpolation(false);  // restarts at breakpoints continue from the true state
  integ->initialize(s);

  // Output times, plus the source's breakpoints so kinks in the innervation are hit exactly.
  const double t0 = initial.t_s, t1 = initial.t_s + duration;
  std::vector<double> stops;
  const long n = static_cast<long>(std::floor(duration / opt.sample_interval_s + 1e-9));
  for (long k = 1; k <= n; ++k) stops.push_back(t0 + k * opt.sample_interval_s);
  if (stops.empty() || stops.back() < t1 - 1e-12) stops.push_back(t1);
  for (double b : source.breakpoints())
    if (b > t0 && b < t1) stops.push_back(b);
  std::sort(stops.begin(), stops.end());
  stops.erase(std::unique(stops.begin(), stops.end(),
                          [](double a, double b) { return std::abs(a - b) < 1e-12; }),
              stops.end());
  const auto bps = source.breakpoints();

  SimulationResult result;
  result.samples.push_back(I.sample(integ->getState()));
  double next_out = t0 + opt.sample_interval_s;
  for (double t : stops) {
    while (integ->getTime() < t - 1e-14) {
      const Integrator::SuccessfulStepStatus st = integ->stepTo(t);
      if (st == Integrator::EndOfSimulation || integ->isSimulationOver())
        throw Error(std::string("integration failed at t = ") + std::to_string(integ->getTime()) +
                    " s: " + integ->getTerminationReasonString(integ->getTerminationReason()));
    }
    const bool is_output = std::abs(t - next_out) < 1e-9 || std::abs(t - t1) < 1e-12;
    if (is_output) {
      result.samples.push_back(I.sample(integ->getState()));
      next_out += opt.sample_interval_s;
      if (opt.progress) opt.progress(t - t0, duration);
    }
    // An innervation kink: restart the integrator's history so it does not step across it.
    if (std::find_if(bps.begin(), bps.end(), [&](double b) { return std::abs(b - t) < 1e-12; }) !=
        bps.end())
      integ->reinitialize(Stage::Velocity, false);
  }
  result.integrator_steps = integ->getNumStepsTaken();
  return result;
}

namespace {
/// Innervation set by a controller between integration intervals.
class HeldInnervation : public InnervationSource {
 public:
  void innervationAt(double, std::vector<double>& a) const override { a = a_; }
  std::vector<double> a_;
};
}  // namespace

SimulationResult Plant::simulateControlled(const Controller& controller, const PlantState& initial,
                                           double duration, double dt,
                                           const SimulationOptions& opt) const {
  PlantData data(*this);
  return simulateControlled(controller, initial, duration, dt, opt, data);
}

SimulationResult Plant::simulateControlled(const Controller& controller, const PlantState& initial,
                                           double duration, double dt, const SimulationOptions& opt,
                                           PlantData& data) const {
  if (!(duration > 0) || !(dt > 0))
    throw Error("simulation duration and control interval must be positive");
  auto& I = dataFor(data);
  HeldInnervation held;
  const Binding bound(I.ctx);
  State s = I.prepare(held, initial, opt.forces);
  const auto integ = I.makeIntegrator(opt);
  // Every control step must end exactly at its time: an interpolated report state would be
  // discarded by reinitialize(), which continues from the integrator's advanced state.
  integ->setAllowInterpolation(false);
  const long n = static_cast<long>(std::llround(duration / dt));
  SimulationResult result;
  PlantState ps;
  auto readState = [&](const State& st) {
    ps.t_s = st.getTime();
    readPose(I.matter, I.ctx, st, ps.pose, &ps.rates);
  };
  readState(s);
  controller(ps, held.a_);
  integ->initialize(s);
  result.samples.push_back(I.sample(integ->getState()));
  for (long k = 1; k <= n; ++k) {
    const double t = initial.t_s + k * dt;
    while (integ->getTime() < t - 1e-14) {
      const Integrator::SuccessfulStepStatus st = integ->stepTo(t);
      if (st == Integrator::EndOfSimulation || integ->isSimulationOver())
        throw Error(std::string("integration failed at t = ") + std::to_string(integ->getTime()) +
                    " s");
    }
    readState(integ->getState());
    if (k < n) {
      controller(ps, held.a_);
      integ->reinitialize(Stage::Velocity, false);
    }
    result.samples.push_back(I.sample(integ->getState()));
    if (opt.progress) opt.progress(t - initial.t_s, duration);
  }
  // The last sample carries the innervation applied over the last interval.
  result.integrator_steps = integ->getNumStepsTaken();
  return result;
}

double Plant::energy(const PlantState& state, const std::vector<double>& a) const {
  PlantData data(*this);
  return energy(state, a, data);
}

double Plant::energy(const PlantState& state, const std::vector<double>& a, PlantData& data) const {
  auto& I = dataFor(data);
  ConstantInnervation src(a);
  const Binding bound(I.ctx);
  I.ctx.source = &src;
  I.ctx.options = EvaluationOptions{false, false, false};
  State s = I.makeState(state);
  I.system.realize(s, Stage::Dynamics);
  return I.system.calcEnergy(s);
}

Eigen::Vector3d Plant::globeAngularAcceleration(const PlantState& state,
                                                const std::vector<double>& a) const {
  PlantData data(*this);
  auto& I = dataFor(data);
  ConstantInnervation src(a);
  const Binding bound(I.ctx);
  I.ctx.source = &src;
  I.ctx.options = EvaluationOptions{};
  State s = I.makeState(state);
  I.system.realize(s, Stage::Acceleration);
  return toEigen(I.matter.getMobilizedBody(I.ctx.globe).getBodyAngularAcceleration(s));
}

}  // namespace strabo
