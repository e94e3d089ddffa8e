#include "plant/mechanics.hpp"

#include <cmath>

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

namespace {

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
        PathPoint pp{pulleyPosition(i, sAt(pose.pulley_s_mm, i))};
        pp.pulley = i;
        if (rates) pp.v = sAt(rates->pulley_v_mm_s, i) * model_.pulleys[static_cast<std::size_t>(i)].axis;
        pts.push_back(pp);
      } else {
        pts.push_back({v.position_mm});
      }
    }
    MusclePathState st;
    st.insertion_H_mm = R_HG * mu.insertion_mm;
    double L = 0, Ldot = 0;
    for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
      const Eigen::Vector3d d = pts[k + 1].p - pts[k].p;
      const double len = d.norm();
      L += len;
      if (rates && len > 0) Ldot += d.dot(pts[k + 1].v - pts[k].v) / len;
    }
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
  for (std::size_t i = 0; i < model_.pulleys.size(); ++i) {
    const auto& p = model_.pulleys[i];
    if (opt.pulley_damping && i < rates.pulley_v_mm_s.size())
      ev.pulley_force_H_mN[i] -= p.damping_mNs_per_mm * rates.pulley_v_mm_s[i] * p.axis;
    ev.pulley_axial_force_mN[i] = ev.pulley_force_H_mN[i].dot(p.axis);
  }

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

void OrbitMechanics::staticTorqueAffine(const OrbitPose& pose, Eigen::MatrixXd& A,
                                        Eigen::Vector3d& b, const std::vector<double>* a_ref) const {
  OrbitRates rates;
  rates.pulley_v_mm_s.assign(model_.pulleys.size(), 0.0);
  torqueAffine(pose, rates, EvaluationOptions{false, false, false}, A, b, a_ref);
}

void OrbitMechanics::torqueAffine(const OrbitPose& pose, const OrbitRates& rates,
                                  const EvaluationOptions& opt, Eigen::MatrixXd& A,
                                  Eigen::Vector3d& b, const std::vector<double>* a_ref) const {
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
