#include "control/generator.hpp"

#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>

#include "control/fixation.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "plant/equilibrium.hpp"

namespace strabo {

namespace {
constexpr int kTerms = 11;
Eigen::Matrix<double, kTerms, 1> features(const Eigen::Vector3d& P) {
  const double x = P.x(), y = P.y(), z = P.z();
  Eigen::Matrix<double, kTerms, 1> f;
  f << 1, x, z, x * x, x * z, z * z, x * x * x, x * x * z, x * z * z, z * z * z, y;
  return f;
}
Eigen::Matrix<double, kTerms, 3> featureJacobian(const Eigen::Vector3d& P) {
  const double x = P.x(), z = P.z();
  Eigen::Matrix<double, kTerms, 3> J = Eigen::Matrix<double, kTerms, 3>::Zero();  // columns d/dx, d/dy, d/dz
  J(1, 0) = 1;
  J(2, 2) = 1;
  J(3, 0) = 2 * x;
  J(4, 0) = z;
  J(4, 2) = x;
  J(5, 2) = 2 * z;
  J(6, 0) = 3 * x * x;
  J(7, 0) = 2 * x * z;
  J(7, 2) = x * x;
  J(8, 0) = z * z;
  J(8, 2) = 2 * x * z;
  J(9, 2) = 3 * z * z;
  J(10, 1) = 1;
  return J;
}
}  // namespace

Eigen::VectorXd NeuralMap::value(const Eigen::Vector3d& P) const { return C * features(P); }
Eigen::MatrixXd NeuralMap::jacobian(const Eigen::Vector3d& P) const { return C * featureJacobian(P); }
std::vector<double> NeuralMap::tonic(const Eigen::Vector3d& P) const {
  const Eigen::VectorXd a = value(P).cwiseMax(0.0).cwiseMin(1.0);
  return {a.data(), a.data() + a.size()};
}

double plantStepTimeConstantS(const Plant& plant, const std::vector<double>& a_from,
                              const std::vector<double>& a_to) {
  const auto& mech = plant.mechanics();
  const EquilibriumResult e0 = solveEquilibrium(mech, a_from);
  EquilibriumOptions eo;
  eo.initial = e0.pose.q_HG;
  const EquilibriumResult e1 = solveEquilibrium(mech, a_to, eo);
  const double total = angleBetweenDeg(e0.pose.q_HG, e1.pose.q_HG);
  if (!(total > 1e-3)) throw Error("plant time constant: the innervation step does not move the eye");
  PlantState s0;
  s0.pose = e0.pose;
  s0.rates.pulley_v_mm_s.assign(s0.pose.pulley_s_mm.size(), 0.0);
  SimulationOptions so;
  so.sample_interval_s = 2e-4;
  const auto r = plant.simulate(ConstantInnervation(a_to), s0, 1.0, so);
  const double goal = (1.0 - std::exp(-1.0)) * total;
  double prev_t = 0, prev_x = 0;
  for (const auto& smp : r.samples) {
    const double x = angleBetweenDeg(e0.pose.q_HG, smp.q_HG);
    if (x >= goal) return prev_t + (smp.t_s - prev_t) * (goal - prev_x) / std::max(1e-12, x - prev_x);
    prev_t = smp.t_s;
    prev_x = x;
  }
  throw Error("plant time constant: the step response does not reach 63.2 % within 1 s");
}

NeuralMap learnNeuralMap(const Plant& plant) {
  const auto& mech = plant.mechanics();
  const auto& model = plant.model();
  auto fix = [&](double h, double v, double torsion, bool fixed) {
    FixationTarget t;
    t.horizontal_deg = h;
    t.vertical_deg = v;
    if (fixed) {
      t.torsion = TorsionMode::Fixed;
      t.torsion_deg = torsion;
    }
    const FixationResult r = solveFixation(mech, t);
    return std::make_pair(Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(
                              r.strand_innervation.data(), static_cast<Eigen::Index>(r.strand_innervation.size()))),
                          quaternionToRotationVector(r.target_q));
  };
  // Cubic in (x, z) over the Listing grid (no torsion there: y = 0).
  std::vector<Eigen::VectorXd> rows, targets;
  const int n = 7;
  const double range = 30.0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      try {
        const auto f = fix(-range + 2 * range * i / (n - 1), -range + 2 * range * j / (n - 1), 0, false);
        rows.push_back(features(f.second).head(kTerms - 1));
        targets.push_back(f.first);
      } catch (const Error&) {
        // unreachable corner of the learning grid: skipped
      }
    }
  if (rows.size() < 20) throw Error("neural map: fewer than 20 of the 49 learning gazes are reachable");
  const auto ns = targets.front().size();
  Eigen::MatrixXd X(static_cast<Eigen::Index>(rows.size()), kTerms - 1), Y(static_cast<Eigen::Index>(rows.size()), ns);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    X.row(static_cast<Eigen::Index>(k)) = rows[k].transpose();
    Y.row(static_cast<Eigen::Index>(k)) = targets[k].transpose();
  }
  NeuralMap map;
  map.C = Eigen::MatrixXd::Zero(ns, kTerms);
  map.C.leftCols(kTerms - 1) = X.colPivHouseholderQr().solve(Y).transpose();
  // Torsional column: central difference at primary position (±2°, CHOSEN small).
  const auto tp = fix(0, 0, 2.0, true), tm = fix(0, 0, -2.0, true);
  map.C.col(kTerms - 1) = (tp.first - tm.first) / (tp.second.y() - tm.second.y());
  const Eigen::Vector3d P10 = quaternionToRotationVector(listingQuaternion(10.0, 0.0, model.eye));
  map.tau_s = plantStepTimeConstantS(plant, map.tonic(Eigen::Vector3d::Zero()), map.tonic(P10));
  return map;
}

GeneratorDrive::GeneratorDrive(const NeuralMap& map, const Eigen::Vector3d& P0, const Eigen::Vector3d& P1,
                               const SaccadeTrajectory& course, std::vector<bool> paused, double pause_above_dps)
    : map_(map), P0_(P0), dP_(P1 - P0), course_(course), paused_(std::move(paused)), pause_above_dps_(pause_above_dps) {}

Eigen::Vector3d GeneratorDrive::command(double t) const { return P0_ + course_.progress(t) * dP_; }
Eigen::Vector3d GeneratorDrive::burst(double t) const { return course_.progressRate(t) * dP_; }

void GeneratorDrive::innervationAt(double t, std::vector<double>& a) const {
  const Eigen::Vector3d P = command(t);
  const Eigen::VectorXd x =
      (map_.value(P) + map_.tau_s * (map_.jacobian(P) * burst(t))).cwiseMax(0.0).cwiseMin(1.0);
  a.assign(x.data(), x.data() + x.size());
  if (units::radToDeg(burst(t).norm()) > pause_above_dps_)
    for (std::size_t k = 0; k < a.size() && k < paused_.size(); ++k)
      if (paused_[k]) a[k] = 0.0;
}

std::vector<double> GeneratorDrive::breakpoints() const {
  return {course_.onset(), course_.onset() + course_.duration()};
}

}  // namespace strabo
