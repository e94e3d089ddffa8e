#include "control/fixation.hpp"

#include <cmath>
#include <sstream>

#include "control/qp.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace strabo {

std::vector<double> strandsFromMuscles(const Model& model, const std::vector<double>& a) {
  std::vector<double> out;
  for (std::size_t m = 0; m < model.muscles.size(); ++m)
    for (std::size_t s = 0; s < model.muscles[m].strands.size(); ++s) out.push_back(a[m]);
  return out;
}

namespace {

/// Per-muscle columns of the static torque: torque = A_m a_m + b.
void muscleAffine(const OrbitMechanics& mech, const OrbitPose& pose, Eigen::MatrixXd& Am,
                  Eigen::Vector3d& b, const std::vector<double>* a_muscle_ref = nullptr) {
  Eigen::MatrixXd As;
  std::vector<double> a_ref;
  if (a_muscle_ref) a_ref = strandsFromMuscles(mech.model(), *a_muscle_ref);
  mech.staticTorqueAffine(pose, As, b, a_muscle_ref ? &a_ref : nullptr);
  const auto& model = mech.model();
  Am.setZero(3, static_cast<Eigen::Index>(model.muscles.size()));
  for (int s = 0; s < mech.strandCount(); ++s) Am.col(mech.strandMuscle(s)) += As.col(s);
}

Eigen::Quaterniond targetOrientation(const FixationTarget& t, EyeSide side) {
  switch (t.torsion) {
    case TorsionMode::Listing: return listingQuaternion(t.horizontal_deg, t.vertical_deg, side);
    case TorsionMode::Fixed:
      return fickToQuaternion({t.horizontal_deg, t.vertical_deg, t.torsion_deg}, side);
    case TorsionMode::Free: break;
  }
  throw Error("internal: free torsion needs solveFixation's outer search");
}

std::string gazeText(const FixationTarget& t) {
  std::ostringstream os;
  os << "(" << t.horizontal_deg << ", " << t.vertical_deg << ") deg";
  return os.str();
}

struct InnerSolution {
  QpResult qp;
  Eigen::VectorXd lb;
  OrbitPose pose;
};

InnerSolution solveAt(const OrbitMechanics& mech, const Eigen::Quaterniond& q,
                      const FixationTarget& t, const FixationOptions& opt, QpSolver& solver) {
  const auto& model = mech.model();
  const auto n = static_cast<Eigen::Index>(model.muscles.size());
  InnerSolution sol;
  sol.pose.q_HG = q;
  sol.pose.pulley_s_mm = mech.equilibratePulleys(q);
  Eigen::MatrixXd A;
  Eigen::Vector3d b;
  // First linearisation at the tonic innervation (exact for uniform strands whatever the point).
  std::vector<double> a_first;
  for (const auto& mu : model.muscles) a_first.push_back(mu.strands.front().tonic_innervation);
  muscleAffine(mech, sol.pose, A, b, &a_first);
  // Scale the torque rows to O(1) so Ipopt's tolerances mean the same for every model.
  double scale = std::max(A.cwiseAbs().maxCoeff(), 1e-9);
  QpProblem p;
  p.Q = 2.0 * Eigen::MatrixXd::Identity(n, n);
  p.c = Eigen::VectorXd::Zero(n);
  p.A = A / scale;
  p.b = -b / scale;
  p.lb = Eigen::VectorXd::Zero(n);
  p.ub = Eigen::VectorXd::Ones(n);
  if (opt.use_tonic_floor) {
    const auto on = muscleOnDirections(mech);
    const Eigen::Vector2d gaze(t.horizontal_deg, t.vertical_deg);
    for (Eigen::Index m = 0; m < n; ++m) {
      const double a0 = model.muscles[static_cast<std::size_t>(m)].strands.front().tonic_innervation;
      const double p_off = std::max(0.0, -gaze.dot(on[static_cast<std::size_t>(m)]));
      p.lb[m] = a0 * std::max(0.0, (opt.p_max_deg - p_off) / opt.p_max_deg);
    }
  }
  sol.lb = p.lb;
  sol.qp = solver.solve(p);
  // Serial-segment strands: torque is only locally affine in a — re-linearise at the solution
  // until it stops moving (sequential QP; one pass is exact for uniform strands).
  for (int it = 0; mech.hasSegments() && sol.qp.converged && it < 30; ++it) {
    const std::vector<double> aref(sol.qp.x.data(), sol.qp.x.data() + sol.qp.x.size());
    muscleAffine(mech, sol.pose, A, b, &aref);
    scale = std::max(A.cwiseAbs().maxCoeff(), 1e-9);
    p.A = A / scale;
    p.b = -b / scale;
    const QpResult prev = sol.qp;
    const QpResult next = solver.solve(p, &prev.x);
    if (!next.converged) break;  // keep the last converged linearisation; 'achieved' checks it
    sol.qp = next;
    if ((next.x - prev.x).cwiseAbs().maxCoeff() < 1e-10) break;
  }
  return sol;
}

}  // namespace

std::vector<Eigen::Vector2d> muscleOnDirections(const OrbitMechanics& mech) {
  OrbitPose pose;
  pose.pulley_s_mm.assign(mech.model().pulleys.size(), 0.0);
  const auto paths = mech.paths(pose);
  std::vector<Eigen::Vector2d> out;
  for (const auto& st : paths) {
    const Eigen::Vector3d arm = st.wrap.tangent_point.cross(st.wrap.pull_direction);
    const Eigen::Quaterniond dq = rotationVectorToQuaternion(1e-3 * arm.normalized());
    const FickAngles f = quaternionToFick(dq, mech.model().eye);
    Eigen::Vector2d d(f.horizontal_deg, f.vertical_deg);
    out.push_back(d.norm() > 0 ? Eigen::Vector2d(d.normalized()) : Eigen::Vector2d::Zero());
  }
  return out;
}

FixationResult solveFixation(const OrbitMechanics& mech, const FixationTarget& target,
                             const FixationOptions& opt) {
  const auto& model = mech.model();
  QpSolver solver;
  FixationResult r;
  InnerSolution sol;
  if (target.torsion == TorsionMode::Free) {
    // Torsion is an unknown: minimise the least effort over Fick torsion (golden section on
    // a bracket of ±15°, where the optimum lies for any physiological model).
    auto effort = [&](double psi, InnerSolution* keep) {
      FixationTarget t = target;
      t.torsion = TorsionMode::Fixed;
      t.torsion_deg = psi;
      InnerSolution s = solveAt(mech, targetOrientation(t, model.eye), t, opt, solver);
      const double f = s.qp.converged ? s.qp.objective : 1e9 + std::abs(psi);
      if (keep) *keep = s;
      return f;
    };
    double lo = -15, hi = 15;
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = effort(x1, nullptr), f2 = effort(x2, nullptr);
    while (hi - lo > 1e-4) {
      if (f1 < f2) { hi = x2; x2 = x1; f2 = f1; x1 = hi - g * (hi - lo); f1 = effort(x1, nullptr); }
      else { lo = x1; x1 = x2; f1 = f2; x2 = lo + g * (hi - lo); f2 = effort(x2, nullptr); }
    }
    const double psi = 0.5 * (lo + hi);
    effort(psi, &sol);
    r.target_q = fickToQuaternion({target.horizontal_deg, target.vertical_deg, psi}, model.eye);
  } else {
    r.target_q = targetOrientation(target, model.eye);
    sol = solveAt(mech, r.target_q, target, opt, solver);
  }
  r.converged = sol.qp.converged && sol.qp.constraint_violation < 1e-7;
  r.iterations = sol.qp.iterations;
  if (!r.converged) {
    std::ostringstream os;
    os << "gaze " << gazeText(target) << " is unreachable: no innervation within bounds "
       << "[a0·c_p, 1] balances the globe there (Ipopt: " << sol.qp.status << ")";
    throw Error(os.str());
  }
  r.lower_bound.assign(sol.lb.data(), sol.lb.data() + sol.lb.size());
  r.muscle_innervation.assign(sol.qp.x.data(), sol.qp.x.data() + sol.qp.x.size());
  for (auto& a : r.muscle_innervation) a = std::clamp(a, 0.0, 1.0);
  r.strand_innervation = strandsFromMuscles(model, r.muscle_innervation);
  EquilibriumOptions eo;
  eo.initial = r.target_q;
  r.achieved = solveEquilibrium(mech, r.strand_innervation, eo);
  r.error_deg = angleBetweenDeg(r.achieved.pose.q_HG, r.target_q);
  return r;
}

std::vector<double> solveTonicInnervation(const OrbitMechanics& mech, double level) {
  const auto& model = mech.model();
  const auto n = static_cast<Eigen::Index>(model.muscles.size());
  OrbitPose pose;
  pose.pulley_s_mm = mech.equilibratePulleys(Eigen::Quaterniond::Identity());
  Eigen::MatrixXd A;
  Eigen::Vector3d b;
  muscleAffine(mech, pose, A, b);
  const double scale = std::max(A.cwiseAbs().maxCoeff(), 1e-9);
  QpProblem p;
  p.Q = 2.0 * Eigen::MatrixXd::Identity(n, n);
  p.c = -2.0 * level * Eigen::VectorXd::Ones(n);
  p.A = A / scale;
  p.b = -b / scale;
  p.lb = Eigen::VectorXd::Zero(n);
  p.ub = Eigen::VectorXd::Ones(n);
  QpSolver solver;
  QpResult r = solver.solve(p);
  for (int it = 0; mech.hasSegments() && r.converged && it < 30; ++it) {
    const std::vector<double> aref(r.x.data(), r.x.data() + r.x.size());
    muscleAffine(mech, pose, A, b, &aref);
    const double sc = std::max(A.cwiseAbs().maxCoeff(), 1e-9);
    p.A = A / sc;
    p.b = -b / sc;
    const QpResult prev = r;
    const QpResult next = solver.solve(p, &prev.x);
    if (!next.converged) break;
    r = next;
    if ((next.x - prev.x).cwiseAbs().maxCoeff() < 1e-10) break;
  }
  if (!r.converged || r.constraint_violation > 1e-7)
    throw Error("no tonic innervation holds this model in primary position (Ipopt: " + r.status + ")");
  return std::vector<double>(r.x.data(), r.x.data() + r.x.size());
}

}  // namespace strabo
