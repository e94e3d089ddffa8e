#include "plant/equilibrium.hpp"

#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/rotation.hpp"

namespace strabo {

Eigen::Vector3d staticGlobeTorque(const OrbitMechanics& mech, const Eigen::Quaterniond& q,
                                  const std::vector<double>& a, std::vector<double>* pulley_s) {
  OrbitPose pose;
  pose.q_HG = q;
  pose.pulley_s_mm = mech.equilibratePulleys(q, pulley_s ? *pulley_s : std::vector<double>{});
  if (pulley_s) *pulley_s = pose.pulley_s_mm;
  OrbitRates rates;
  rates.pulley_v_mm_s.assign(pose.pulley_s_mm.size(), 0.0);
  return mech.evaluate(pose, rates, a, EvaluationOptions{false, false, false}).globe_torque_H_mNmm;
}

EquilibriumResult solveEquilibrium(const OrbitMechanics& mech, const std::vector<double>& a,
                                   const EquilibriumOptions& opt) {
  for (double x : a)
    if (!(x >= 0.0 && x <= 1.0))
      throw Error("innervation " + std::to_string(x) + " is outside [0, 1]");
  Eigen::Quaterniond q = opt.initial.normalized();
  std::vector<double> s;
  Eigen::Vector3d tau = staticGlobeTorque(mech, q, a, &s);
  EquilibriumResult r;
  const double h = 1e-6;  // rad, finite-difference step for the Jacobian
  for (int it = 0; it < opt.max_iterations; ++it) {
    r.iterations = it;
    if (tau.norm() < opt.torque_tolerance_mNmm) break;
    Eigen::Matrix3d J;
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector3d dv = Eigen::Vector3d::Zero();
      dv[j] = h;
      std::vector<double> sj = s;
      J.col(j) = (staticGlobeTorque(mech, rotationVectorToQuaternion(dv) * q, a, &sj) - tau) / h;
    }
    Eigen::Vector3d step = J.fullPivLu().solve(-tau);
    if (!step.allFinite()) throw Error("equilibrium: singular stiffness (is the eye held at all?)");
    // Limit steps to 10 degrees, then backtrack until the residual falls.
    const double maxStep = 10.0 * M_PI / 180.0;
    if (step.norm() > maxStep) step *= maxStep / step.norm();
    double lambda = 1.0;
    bool improved = false;
    for (int ls = 0; ls < 30; ++ls) {
      const Eigen::Quaterniond qn = (rotationVectorToQuaternion(lambda * step) * q).normalized();
      std::vector<double> sn = s;
      const Eigen::Vector3d tn = staticGlobeTorque(mech, qn, a, &sn);
      if (tn.norm() < tau.norm() * (1 - 1e-4 * lambda) || tn.norm() < opt.torque_tolerance_mNmm) {
        q = qn;
        s = sn;
        tau = tn;
        improved = true;
        break;
      }
      lambda *= 0.5;
    }
    if (!improved) break;
  }
  r.residual_torque_mNmm = tau.norm();
  if (!(r.residual_torque_mNmm < opt.torque_tolerance_mNmm)) {
    std::ostringstream os;
    os << "forward equilibrium did not converge: residual torque " << r.residual_torque_mNmm
       << " mN·mm after " << r.iterations << " iterations (the innervation may have no "
       << "equilibrium within the orbit)";
    throw Error(os.str());
  }
  r.pose.q_HG = q;
  r.pose.pulley_s_mm = s;
  return r;
}

}  // namespace strabo
