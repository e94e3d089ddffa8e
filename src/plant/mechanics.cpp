#include "plant/mechanics.hpp"

#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/rotation.hpp"
#include "plant/muscle_law.hpp"

namespace strabo {

OrbitMechanics::OrbitMechanics(Model model) : model_(std::move(model)) {
  // Insertions are attachments on the globe surface: the file gives them to 0.05 mm
  // (validateModel); place them exactly on the sphere so no path point lies inside it.
  for (auto& mu : model_.muscles)
    mu.insertion_mm *= model_.globe.radius_mm / mu.insertion_mm.norm();
  for (std::size_t m = 0; m < model_.muscles.size(); ++m)
    for (std::size_t s = 0; s < model_.muscles[m].strands.size(); ++s) {
      strand_muscle_.push_back(static_cast<int>(m));
      ++strand_count_;
    }
  for (std::size_t i = 0; i < model_.pulleys.size(); ++i)
    if (model_.pulleys[i].kind == PulleyKind::Physiological) phys_.push_back(static_cast<int>(i));
  // GL–OL couplings: the GL material point `attach` anterior of the pulley in primary position
  // sits at the fraction ξ = (d_op + rest) / l_GL of the GL's contractile length.
  coupling_fraction_.assign(model_.elastics.size(), 0.0);
  coupling_muscle_.assign(model_.elastics.size(), -1);
  if (!model_.elastics.empty()) {
    const auto st = paths(OrbitPose{});
    for (std::size_t e = 0; e < model_.elastics.size(); ++e) {
      const auto& el = model_.elastics[e];
      if (el.kind != ElasticSpec::Kind::Coupling) continue;
      const int m = [&] {
        for (std::size_t k = 0; k < model_.muscles.size(); ++k)
          if (model_.muscles[k].name == el.muscle) return static_cast<int>(k);
        return -1;
      }();
      coupling_muscle_[e] = m;
      const auto& mu = model_.muscles[static_cast<std::size_t>(m)];
      const auto& ps = st[static_cast<std::size_t>(m)];
      coupling_fraction_[e] = (ps.pre_pulley_length_mm + el.attach_mm) /
                              (ps.path_length_mm - mu.tendon_length_mm);
    }
  }
}

bool OrbitMechanics::hasSegments() const {
  for (const auto& mu : model_.muscles)
    if (mu.segment_area.size() > 1) return true;
  return false;
}

Eigen::Vector3d OrbitMechanics::pulleyPosition(int i, double s) const {
  const auto& p = model_.pulleys[static_cast<std::size_t>(i)];
  return p.position_mm + s * p.axis;
}

Eigen::Vector3d OrbitMechanics::pulleyPosition(int i, const OrbitPose& pose) const {
  const auto k = static_cast<std::size_t>(i);
  const auto& p = model_.pulleys[k];
  if (p.kind == PulleyKind::Physiological)
    return k < pose.pulley_d_mm.size() ? Eigen::Vector3d(p.position_mm + pose.pulley_d_mm[k]) : p.position_mm;
  return p.position_mm + (k < pose.pulley_s_mm.size() ? pose.pulley_s_mm[k] : 0.0) * p.axis;
}

namespace {

// Contact of a physiological pulley with the globe (CHOSEN: 0.1 mm clearance, 10 N/mm — a
// 1 N push, far above any muscle force here, moves it 0.1 mm; the path code needs the point
// before the globe strictly outside it).
constexpr double kContactClearance_mm = 0.1;
constexpr double kContactStiffness_mN_per_mm = 1e4;

struct PathPoint {
  Eigen::Vector3d p;
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  int pulley = -1;
};

double sAt(const std::vector<double>& s, int i) {
  return static_cast<std::size_t>(i) < s.size() ? s[static_cast<std::size_t>(i)] : 0.0;
}

}  // namespace

std::vector<MusclePathState> OrbitMechanics::paths(const OrbitPose& pose,
                                                   const OrbitRates* rates) const {
  const double R = model_.globe.radius_mm;
  const Eigen::Matrix3d R_HG = pose.q_HG.normalized().toRotationMatrix();
  std::vector<MusclePathState> out;
  out.reserve(model_.muscles.size());
  std::vector<PathPoint> pts;
  for (const auto& mu : model_.muscles) {
    pts.clear();
    pts.push_back({mu.origin_mm});
    for (const auto& v : mu.via) {
      if (v.is_pulley) {
        const int i = model_.pulleyIndex(v.name);
        const auto k = static_cast<std::size_t>(i);
        PathPoint pp{pulleyPosition(i, pose)};
        pp.pulley = i;
        if (rates) {
          if (model_.pulleys[k].kind == PulleyKind::Physiological)
            pp.v = k < rates->pulley_vel_mm_s.size() ? rates->pulley_vel_mm_s[k] : Eigen::Vector3d::Zero();
          else
            pp.v = sAt(rates->pulley_v_mm_s, i) * model_.pulleys[k].axis;
        }
        pts.push_back(pp);
      } else {
        pts.push_back({v.position_mm});
      }
    }
    MusclePathState st;
    st.insertion_H_mm = R_HG * mu.insertion_mm;
    double L = 0, Ldot = 0;
    bool before_pulley = true;
    for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
      const Eigen::Vector3d d = pts[k + 1].p - pts[k].p;
      const double len = d.norm();
      L += len;
      if (rates && len > 0) Ldot += d.dot(pts[k + 1].v - pts[k].v) / len;
      if (before_pulley && pts[k + 1].pulley >= 0) {
        st.pre_pulley_length_mm = L;
        st.pre_pulley_rate_mm_s = Ldot;
        before_pulley = false;
      }
    }
    if (pts.back().p.norm() <= R)
      throw Error("muscle " + mu.name + ": its path point before the globe lies inside the globe (" +
                  std::to_string(pts.back().p.norm()) + " mm from the centre): a pulley moved into the globe");
    st.wrap = wrapOverSphere(pts.back().p, st.insertion_H_mm, R);
    L += st.wrap.length_mm;
    if (rates) {
      // d/dt of the last segment: the tangent point's sliding is stationary (cancels the arc's
      // change), so only the material velocity of the globe at T and the previous point count.
      const Eigen::Vector3d vT = rates->w_HG_H.cross(st.wrap.tangent_point);
      Ldot += (-st.wrap.pull_direction).dot(vT - pts.back().v);
    }
    for (const auto& pp : pts) st.points_mm.push_back(pp.p);
    st.points_mm.push_back(st.wrap.tangent_point);
    if (st.wrap.wraps) st.points_mm.push_back(st.insertion_H_mm);
    st.path_length_mm = L;
    st.path_rate_mm_s = Ldot;
    st.muscle_length_mm = L - mu.tendon_length_mm;
    st.strain = st.muscle_length_mm / mu.relaxed_length_mm - 1.0;
    out.push_back(std::move(st));
  }
  return out;
}

OrbitEvaluation OrbitMechanics::evaluate(const OrbitPose& pose, const OrbitRates& rates,
                                         const std::vector<double>& a,
                                         const EvaluationOptions& opt) const {
  if (static_cast<int>(a.size()) != strand_count_)
    throw Error("internal: innervation has " + std::to_string(a.size()) + " values for " +
                std::to_string(strand_count_) + " strands");
  OrbitEvaluation ev;
  ev.muscles = paths(pose, &rates);
  ev.pulley_force_H_mN.assign(model_.pulleys.size(), Eigen::Vector3d::Zero());
  ev.pulley_axial_force_mN.assign(model_.pulleys.size(), 0.0);
  const auto& law = model_.law;
  double energy = 0;
  std::size_t strand = 0;
  for (std::size_t m = 0; m < model_.muscles.size(); ++m) {
    const auto& mu = model_.muscles[m];
    auto& st = ev.muscles[m];
    const double fl = muscle_law::activeForceLength(law, st.strain);
    const double fp = muscle_law::passiveForceLength(law, st.strain);
    const double vn = st.path_rate_mm_s / (mu.relaxed_length_mm * mu.max_velocity_L0_per_s);
    const double fv = opt.force_velocity ? muscle_law::forceVelocity(law, vn) : 1.0;
    const double Ifl = muscle_law::activeForceLengthIntegral(law, st.strain);
    const double Ifp = muscle_law::passiveForceLengthIntegral(law, st.strain);
    for (const auto& s : mu.strands) {
      const double Fmax = s.area_fraction * mu.max_force_mN;
      const double ai = mu.innervation_gain * a[strand++];
      if (s.inserts_on_pulley || s.relaxed_length_mm > 0) {
        // A layer with its own relaxed length; the OL ends on the pulley.
        const double L0 = s.relaxed_length_mm > 0 ? s.relaxed_length_mm : mu.relaxed_length_mm;
        const double len = s.inserts_on_pulley ? st.pre_pulley_length_mm : st.muscle_length_mm;
        const double rate = s.inserts_on_pulley ? st.pre_pulley_rate_mm_s : st.path_rate_mm_s;
        const double e = len / L0 - 1.0;
        const double v = rate / (L0 * mu.max_velocity_L0_per_s);
        const double act = Fmax * ai * muscle_law::activeForceLength(law, e) *
                           (opt.force_velocity ? muscle_law::forceVelocity(law, v) : 1.0);
        const double pas = Fmax * mu.passive_factor * muscle_law::passiveForceLength(law, e);
        energy += Fmax * L0 * (ai * muscle_law::activeForceLengthIntegral(law, e) +
                               mu.passive_factor * muscle_law::passiveForceLengthIntegral(law, e));
        if (s.inserts_on_pulley) {
          st.ol_strain = e;
          st.ol_tension_mN += act + pas;
        } else {
          st.active_mN += act;
          st.passive_mN += pas;
        }
        continue;
      }
      if (mu.segment_area.size() > 1) {
        const auto ser = muscle_law::solveSerial(law, mu.segment_area, ai, fv, mu.passive_factor, st.strain);
        st.active_mN += Fmax * ser.active;
        st.passive_mN += Fmax * (ser.tension - ser.active);
        energy += Fmax * mu.relaxed_length_mm * ser.energy;
        if (st.segment_strain.empty()) st.segment_strain = ser.strain;
        continue;
      }
      st.active_mN += Fmax * ai * fl * fv;
      st.passive_mN += Fmax * mu.passive_factor * fp;
      energy += Fmax * mu.relaxed_length_mm * (ai * Ifl + mu.passive_factor * Ifp);
    }
    st.tension_mN = st.active_mN + st.passive_mN;
    if (st.ol_tension_mN != 0) {
      // The OL pulls its pulley (the first via point) toward the previous path point.
      const int i = model_.pulleyIndex(mu.via.front().name);
      ev.pulley_force_H_mN[static_cast<std::size_t>(i)] +=
          st.ol_tension_mN * (st.points_mm[0] - st.points_mm[1]).normalized();
    }
  }
  // Elastic strands: suspensions, bands, GL–OL couplings (forces on pulleys and the globe).
  const Eigen::Matrix3d R_HG = pose.q_HG.normalized().toRotationMatrix();
  ev.elastic_length_mm.assign(model_.elastics.size(), 0.0);
  ev.elastic_tension_mN.assign(model_.elastics.size(), 0.0);
  Eigen::Vector3d elastic_torque = Eigen::Vector3d::Zero();
  auto endPoint = [&](const ElasticEnd& e) -> Eigen::Vector3d {
    switch (e.kind) {
      case ElasticEnd::Kind::Orbit: return e.position_mm;
      case ElasticEnd::Kind::Globe: return R_HG * e.position_mm;
      case ElasticEnd::Kind::Pulley: return pulleyPosition(model_.pulleyIndex(e.pulley), pose);
    }
    return Eigen::Vector3d::Zero();
  };
  auto applyAt = [&](const ElasticEnd& e, const Eigen::Vector3d& at, const Eigen::Vector3d& F) {
    if (e.kind == ElasticEnd::Kind::Pulley)
      ev.pulley_force_H_mN[static_cast<std::size_t>(model_.pulleyIndex(e.pulley))] += F;
    else if (e.kind == ElasticEnd::Kind::Globe)
      elastic_torque += at.cross(F);
  };
  for (std::size_t k = 0; k < model_.elastics.size(); ++k) {
    const auto& el = model_.elastics[k];
    if (el.kind == ElasticSpec::Kind::Coupling) {
      auto& st = ev.muscles[static_cast<std::size_t>(coupling_muscle_[k])];
      const double l = coupling_fraction_[k] * st.muscle_length_mm - st.pre_pulley_length_mm;
      const double stiff = el.scale_mN / el.rest_length_mm;
      const double T = stiff * (l - el.rest_length_mm);
      energy += 0.5 * stiff * (l - el.rest_length_mm) * (l - el.rest_length_mm);
      ev.elastic_length_mm[k] = l;
      ev.elastic_tension_mN[k] = T;
      // dW/dL_path = ξ·T along the whole GL path; -dW/dp = T·(p - prev)/|p - prev| on the pulley.
      st.tension_mN += coupling_fraction_[k] * T;
      const int i = model_.pulleyIndex(el.a.pulley);
      ev.pulley_force_H_mN[static_cast<std::size_t>(i)] += T * (st.points_mm[1] - st.points_mm[0]).normalized();
      continue;
    }
    const Eigen::Vector3d pa = endPoint(el.a), pb = endPoint(el.b);
    const Eigen::Vector3d d = pb - pa;
    const double l = d.norm();
    const double x = l / el.rest_length_mm - 1.0;
    double T = 0;
    if (x > 0) {
      if (el.exponent > 0) {
        T = el.scale_mN * std::expm1(el.exponent * x);
        energy += el.scale_mN * el.rest_length_mm * (std::expm1(el.exponent * x) / el.exponent - x);
      } else {
        T = el.scale_mN * x;
        energy += 0.5 * el.scale_mN * el.rest_length_mm * x * x;
      }
    }
    ev.elastic_length_mm[k] = l;
    ev.elastic_tension_mN[k] = T;
    if (T > 0 && l > 0) {
      const Eigen::Vector3d u = d / l;
      applyAt(el.a, pa, T * u);
      applyAt(el.b, pb, -T * u);
    }
  }
  for (std::size_t m = 0; m < model_.muscles.size(); ++m) {
    const auto& mu = model_.muscles[m];
    auto& st = ev.muscles[m];
    st.torque_H_mNmm = st.tension_mN * st.wrap.tangent_point.cross(st.wrap.pull_direction);
    ev.muscle_torque_H_mNmm += st.torque_H_mNmm;
    // Forces on pulley rings: T (û_prev + û_next).
    std::size_t k = 1;
    for (const auto& v : mu.via) {
      if (v.is_pulley) {
        const int i = model_.pulleyIndex(v.name);
        const Eigen::Vector3d& p = st.points_mm[k];
        const Eigen::Vector3d& prev = st.points_mm[k - 1];
        const Eigen::Vector3d& next = st.points_mm[k + 1];
        const Eigen::Vector3d F = st.tension_mN * ((prev - p).normalized() + (next - p).normalized());
        ev.pulley_force_H_mN[static_cast<std::size_t>(i)] += F;
      }
      ++k;
    }
  }
  // A physiological pulley rests on the globe rather than enter it: frictionless contact, a
  // stiff radial penalty within kContactClearance_mm of the surface (no torque on the globe).
  for (int i : phys_) {
    const Eigen::Vector3d x = pulleyPosition(i, pose);
    const double pen = model_.globe.radius_mm + kContactClearance_mm - x.norm();
    if (pen > 0) {
      ev.pulley_force_H_mN[static_cast<std::size_t>(i)] += kContactStiffness_mN_per_mm * pen * x.normalized();
      energy += 0.5 * kContactStiffness_mN_per_mm * pen * pen;
    }
  }
  for (std::size_t i = 0; i < model_.pulleys.size(); ++i) {
    const auto& p = model_.pulleys[i];
    if (p.kind == PulleyKind::Physiological) {
      if (opt.pulley_damping && i < rates.pulley_vel_mm_s.size())
        ev.pulley_force_H_mN[i] -= p.damping_mNs_per_mm * rates.pulley_vel_mm_s[i];
    } else if (opt.pulley_damping && i < rates.pulley_v_mm_s.size()) {
      ev.pulley_force_H_mN[i] -= p.damping_mNs_per_mm * rates.pulley_v_mm_s[i] * p.axis;
    }
    ev.pulley_axial_force_mN[i] = ev.pulley_force_H_mN[i].dot(p.axis);
  }
  ev.muscle_torque_H_mNmm += elastic_torque;

  const Eigen::Vector3d theta = quaternionToRotationVector(pose.q_HG);
  const auto& rs = model_.globe.restraint;
  ev.restraint_torque_H_mNmm = -rs.stiffness_mNmm_per_rad * theta;
  if (opt.restraint_damping) ev.restraint_torque_H_mNmm -= rs.damping_mNmms_per_rad * rates.w_HG_H;
  energy += 0.5 * rs.stiffness_mNmm_per_rad * theta.squaredNorm();
  ev.globe_torque_H_mNmm = ev.muscle_torque_H_mNmm + ev.restraint_torque_H_mNmm;
  ev.potential_energy_uJ = energy;
  return ev;
}

double OrbitMechanics::pulleyAxialResidual(int muscle, int pulley, double s,
                                           const Eigen::Quaterniond& q) const {
  // Geometry only: unit vectors from the ring to its neighbours, projected on the rod.
  OrbitPose pose;
  pose.q_HG = q;
  pose.pulley_s_mm.assign(model_.pulleys.size(), 0.0);
  pose.pulley_s_mm[static_cast<std::size_t>(pulley)] = s;
  // Only this muscle's path is needed; compute all (six muscles, cheap).
  const auto st = paths(pose)[static_cast<std::size_t>(muscle)];
  const auto& mu = model_.muscles[static_cast<std::size_t>(muscle)];
  std::size_t k = 1;
  for (const auto& v : mu.via) {
    if (v.is_pulley && model_.pulleyIndex(v.name) == pulley) {
      const Eigen::Vector3d& p = st.points_mm[k];
      const Eigen::Vector3d u = (st.points_mm[k - 1] - p).normalized() +
                                (st.points_mm[k + 1] - p).normalized();
      return u.dot(model_.pulleys[static_cast<std::size_t>(pulley)].axis);
    }
    ++k;
  }
  return 0.0;
}

std::vector<double> OrbitMechanics::equilibratePulleys(const Eigen::Quaterniond& q,
                                                       const std::vector<double>& s0) const {
  std::vector<double> s(model_.pulleys.size(), 0.0);
  for (std::size_t m = 0; m < model_.muscles.size(); ++m) {
    for (const auto& v : model_.muscles[m].via) {
      if (!v.is_pulley) continue;
      const int i = model_.pulleyIndex(v.name);
      if (model_.pulleys[static_cast<std::size_t>(i)].kind != PulleyKind::Idealized) continue;
      const int mi = static_cast<int>(m);
      auto g = [&](double x) { return pulleyAxialResidual(mi, i, x, q); };
      // g is decreasing in s (the path length is convex along the rod). Bracket, then
      // safeguarded Newton (secant derivative) inside the bracket.
      double x = sAt(s0, i);
      double gx = g(x);
      double lo = x, hi = x, glo = gx, ghi = gx;
      double step = 0.5;
      int guard = 0;
      while (glo < 0 && guard++ < 60) { hi = lo; ghi = glo; lo -= step; glo = g(lo); step *= 1.6; }
      step = 0.5;
      guard = 0;
      while (ghi > 0 && guard++ < 60) { lo = hi; glo = ghi; hi += step; ghi = g(hi); step *= 1.6; }
      if (glo < 0 || ghi > 0)
        throw Error("pulley '" + model_.pulleys[static_cast<std::size_t>(i)].name +
                    "' has no equilibrium along its axis: its rod does not cross the muscle path");
      x = std::clamp(x, lo, hi);
      for (int it = 0; it < 100; ++it) {
        gx = g(x);
        if (std::abs(gx) < 1e-13) break;
        if (gx > 0) { lo = x; glo = gx; } else { hi = x; ghi = gx; }
        const double h = 1e-6;
        const double dg = (g(x + h) - gx) / h;
        double xn = (dg < 0) ? x - gx / dg : 0.5 * (lo + hi);
        if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);
        if (std::abs(xn - x) < 1e-12) { x = xn; break; }
        x = xn;
        if (hi - lo < 1e-12) break;
      }
      s[static_cast<std::size_t>(i)] = x;
    }
  }
  return s;
}

Eigen::VectorXd OrbitMechanics::stackPulleyForces(const OrbitEvaluation& ev) const {
  Eigen::VectorXd g(3 * static_cast<Eigen::Index>(phys_.size()));
  for (std::size_t k = 0; k < phys_.size(); ++k)
    g.segment<3>(static_cast<Eigen::Index>(3 * k)) = ev.pulley_force_H_mN[static_cast<std::size_t>(phys_[k])];
  return g;
}

Eigen::MatrixXd OrbitMechanics::pulleyForceJacobian(const OrbitPose& pose, const std::vector<double>& a,
                                                    const Eigen::VectorXd& g0, const Eigen::Vector3d* tau0,
                                                    Eigen::MatrixXd* dtau) const {
  const auto n = g0.size();
  const double h = 1e-6;  // mm, finite-difference step
  Eigen::MatrixXd J(n, n);
  if (dtau) dtau->resize(3, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    OrbitPose p = pose;
    p.pulley_d_mm[static_cast<std::size_t>(phys_[static_cast<std::size_t>(j / 3)])][static_cast<int>(j % 3)] += h;
    const OrbitEvaluation ev = evaluate(p, OrbitRates{}, a, EvaluationOptions{false, false, false});
    J.col(j) = (stackPulleyForces(ev) - g0) / h;
    if (dtau && tau0) dtau->col(j) = (ev.globe_torque_H_mNmm - *tau0) / h;
  }
  return J;
}

void OrbitMechanics::equilibrateNodes(OrbitPose& pose, const std::vector<double>& a) const {
  const int n = 3 * static_cast<int>(phys_.size());
  if (n == 0) return;
  pose.pulley_d_mm.resize(model_.pulleys.size(), Eigen::Vector3d::Zero());
  struct Eval { Eigen::VectorXd g; double U; };
  auto eval = [&](const OrbitPose& p) {
    const auto ev = evaluate(p, OrbitRates{}, a, EvaluationOptions{false, false, false});
    return Eval{stackPulleyForces(ev), ev.potential_energy_uJ};
  };
  auto shifted = [&](const OrbitPose& p, const Eigen::VectorXd& dx) {
    OrbitPose q = p;
    for (std::size_t k = 0; k < phys_.size(); ++k)
      q.pulley_d_mm[static_cast<std::size_t>(phys_[k])] += dx.segment<3>(static_cast<Eigen::Index>(3 * k));
    return q;
  };
  // Newton on the force balance (the forces are -dU/dx), globalised by a line search on U.
  Eval cur = eval(pose);
  const double tol = 1e-7;  // mN
  for (int it = 0; it < 60 && cur.g.norm() > tol; ++it) {
    const Eigen::MatrixXd J = pulleyForceJacobian(pose, a, cur.g);
    // J = -Hessian of U. Newton step on the force; steepest descent if not a descent direction.
    Eigen::VectorXd step = J.fullPivLu().solve(-cur.g);
    if (!step.allFinite() || cur.g.dot(step) <= 0) step = cur.g / std::max(J.norm(), 1e-9);
    const double maxStep = 2.0;  // mm
    if (step.norm() > maxStep) step *= maxStep / step.norm();
    double lambda = 1.0;
    bool moved = false;
    for (int ls = 0; ls < 40; ++ls) {
      const OrbitPose trial = shifted(pose, lambda * step);
      Eval nx;
      try { nx = eval(trial); } catch (const Error&) { lambda *= 0.5; continue; }
      if (nx.U < cur.U - 1e-4 * lambda * cur.g.dot(step) || nx.g.norm() < cur.g.norm()) {
        pose = trial;
        cur = nx;
        moved = true;
        break;
      }
      lambda *= 0.5;
    }
    if (!moved) break;
  }
  if (!(cur.g.norm() <= 1e-5)) {
    std::ostringstream os;
    os << "physiological pulleys found no equilibrium: residual force " << cur.g.norm()
       << " mN (the suspensions cannot hold the muscle paths at this gaze and innervation)";
    throw Error(os.str());
  }
}

void OrbitMechanics::quasiStaticPulleys(OrbitPose& pose, OrbitRates& rates, const std::vector<double>& a) const {
  if (phys_.empty()) return;
  equilibrateNodes(pose, a);
  const EvaluationOptions stat{false, false, false};
  auto forces = [&](const OrbitPose& p) { return stackPulleyForces(evaluate(p, OrbitRates{}, a, stat)); };
  const Eigen::VectorXd g0 = forces(pose);
  const Eigen::MatrixXd J = pulleyForceJacobian(pose, a, g0);
  const Eigen::Index n = g0.size();
  const double h = 1e-6;  // rad, along ω
  // ∂g/∂φ·ω by one directional difference along the rotation the globe makes in a step.
  Eigen::VectorXd gdot = Eigen::VectorXd::Zero(n);
  const double wn = rates.w_HG_H.norm();
  if (wn > 0) {
    OrbitPose p = pose;
    p.q_HG = rotationVectorToQuaternion((h / wn) * rates.w_HG_H) * pose.q_HG;
    gdot = (forces(p) - g0) * (wn / h);
  }
  const Eigen::VectorXd v = J.fullPivLu().solve(-gdot);
  rates.pulley_vel_mm_s.assign(model_.pulleys.size(), Eigen::Vector3d::Zero());
  for (std::size_t k = 0; k < phys_.size(); ++k)
    rates.pulley_vel_mm_s[static_cast<std::size_t>(phys_[k])] = v.segment<3>(static_cast<Eigen::Index>(3 * k));
}

OrbitPose OrbitMechanics::staticPose(const Eigen::Quaterniond& q, const std::vector<double>& a,
                                     const OrbitPose* hint) const {
  OrbitPose pose;
  pose.q_HG = q;
  pose.pulley_s_mm = equilibratePulleys(q, hint ? hint->pulley_s_mm : std::vector<double>{});
  if (hint) pose.pulley_d_mm = hint->pulley_d_mm;
  equilibrateNodes(pose, a);
  return pose;
}

void OrbitMechanics::staticTorqueAffine(const OrbitPose& pose, Eigen::MatrixXd& A,
                                        Eigen::Vector3d& b, const std::vector<double>* a_ref) const {
  OrbitRates rates;
  rates.pulley_v_mm_s.assign(model_.pulleys.size(), 0.0);
  if (phys_.empty()) {
    torqueAffine(pose, rates, EvaluationOptions{false, false, false}, A, b, a_ref);
    return;
  }
  // Physiological pulleys move with the innervation: differentiate the torque with the
  // pulleys re-equilibrated. Implicit function theorem at the balance g(d, a) = 0:
  //   dτ/da = ∂τ/∂a + ∂τ/∂d · dd/da,   dd/da = −(∂g/∂d)⁻¹ ∂g/∂a,
  // each partial by one forward difference at the balanced pose (3·pulleys + strands
  // evaluations, against one warm-started Newton solve per strand for differencing the
  // re-equilibrated torque directly; they agree to 3e-7 relative, tests/test_pulleys.cpp).
  const EvaluationOptions stat{false, false, false};
  const std::vector<double> a0 = a_ref ? *a_ref : std::vector<double>(static_cast<std::size_t>(strand_count_), 0.0);
  const OrbitPose p0 = staticPose(pose.q_HG, a0, &pose);
  const OrbitEvaluation ev0 = evaluate(p0, rates, a0, stat);
  const Eigen::Vector3d tau0 = ev0.globe_torque_H_mNmm;
  const Eigen::VectorXd g0 = stackPulleyForces(ev0);
  const Eigen::Index n = g0.size();
  Eigen::MatrixXd Td;
  const Eigen::MatrixXd Gd = pulleyForceJacobian(p0, a0, g0, &tau0, &Td);
  Eigen::MatrixXd Ga(n, strand_count_), Ta(3, strand_count_);
  for (int j = 0; j < strand_count_; ++j) {
    std::vector<double> aj = a0;
    const auto k = static_cast<std::size_t>(j);
    const double h = aj[k] + 1e-5 <= 1.0 ? 1e-5 : -1e-5;
    aj[k] += h;
    const OrbitEvaluation ev = evaluate(p0, rates, aj, stat);
    Ga.col(j) = (stackPulleyForces(ev) - g0) / h;
    Ta.col(j) = (ev.globe_torque_H_mNmm - tau0) / h;
  }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(Gd);
  if (!lu.isInvertible())
    throw Error("physiological pulleys: the force balance is singular at this pose (no unique pulley response)");
  A = Ta - Td * lu.solve(Ga);
  b = tau0 - A * Eigen::Map<const Eigen::VectorXd>(a0.data(), strand_count_);
}

void OrbitMechanics::torqueAffine(const OrbitPose& pose, const OrbitRates& rates,
                                  const EvaluationOptions& opt, Eigen::MatrixXd& A,
                                  Eigen::Vector3d& b, const std::vector<double>* a_ref) const {
  if (!phys_.empty() || !model_.elastics.empty()) {
    // Layers with their own lengths, couplings, bands: at a fixed pose the torque is still
    // affine in a (uniform strands); take it from the evaluation itself.
    std::vector<double> a(static_cast<std::size_t>(strand_count_), 0.0);
    b = evaluate(pose, rates, a, opt).globe_torque_H_mNmm;
    A.setZero(3, strand_count_);
    for (int j = 0; j < strand_count_; ++j) {
      a.assign(a.size(), 0.0);
      a[static_cast<std::size_t>(j)] = 1.0;
      A.col(j) = evaluate(pose, rates, a, opt).globe_torque_H_mNmm - b;
    }
    return;
  }
  const auto st = paths(pose, &rates);
  A.setZero(3, strand_count_);
  b.setZero();
  const auto& law = model_.law;
  int strand = 0;
  for (std::size_t m = 0; m < model_.muscles.size(); ++m) {
    const auto& mu = model_.muscles[m];
    const Eigen::Vector3d arm = st[m].wrap.tangent_point.cross(st[m].wrap.pull_direction);
    const double fl = muscle_law::activeForceLength(law, st[m].strain);
    const double fp = muscle_law::passiveForceLength(law, st[m].strain);
    const double vn = st[m].path_rate_mm_s / (mu.relaxed_length_mm * mu.max_velocity_L0_per_s);
    const double fv = opt.force_velocity ? muscle_law::forceVelocity(law, vn) : 1.0;
    for (const auto& s : mu.strands) {
      const double Fmax = s.area_fraction * mu.max_force_mN;
      if (mu.segment_area.size() > 1) {
        // Serial segments: tension is not affine in a; linearise at the reference innervation.
        const double aref = a_ref && static_cast<std::size_t>(strand) < a_ref->size() ? (*a_ref)[static_cast<std::size_t>(strand)] : 0.0;
        const double g = mu.innervation_gain;
        const auto ser = muscle_law::solveSerial(law, mu.segment_area, g * aref, fv, mu.passive_factor, st[m].strain);
        A.col(strand++) = g * Fmax * ser.dtension_da * arm;
        b += Fmax * (ser.tension - ser.dtension_da * g * aref) * arm;
        continue;
      }
      A.col(strand++) = mu.innervation_gain * Fmax * fl * fv * arm;
      b += mu.passive_factor * Fmax * fp * arm;
    }
  }
  const auto& rs = model_.globe.restraint;
  b += -rs.stiffness_mNmm_per_rad * quaternionToRotationVector(pose.q_HG);
  if (opt.restraint_damping) b -= rs.damping_mNmms_per_rad * rates.w_HG_H;
}

}  // namespace strabo
