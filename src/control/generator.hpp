// A commutative saccade generator (Quaia & Optican 1998; Raphan 1998): a 3-D burst generator
// and neural integrator acting on an eye-velocity command with no Listing correction, mapped
// to the strands by a fixed linear "neural" map.
//
// Command. The integrator's state P is a head-frame rotation vector (rad). A saccade from P0 to
// P1 (the rotation vectors of Listing's orientations of the start and target gazes: the 2-D
// target becomes a torsion-free 3-D command) has the burst Ṗ = (P1 − P0)·ṡ(t) along a fixed
// direction, ṡ from the human main sequence (SaccadeTrajectory); P = ∫Ṗ is a plain vector
// integral — commutative. Nothing multiplies the velocity by the current orientation (the
// non-commutative q̇ = ½ωq integrator of Tweed & Vilis 1987 is what Listing's law would
// otherwise need): whether the eye obeys Listing's law is left to the plant.
//
// Map. a(t) = clamp(m(P) + τ·J(P)·Ṗ, 0, 1) per strand: the static map m of the integrator's
// output plus the pulse through its Jacobian J = ∂m/∂P — the first-order pulse–step of Robinson
// 1970 in three dimensions; the strands of the movement's antagonists (ON direction within 60°
// of the movement's opposite) are silenced while the burst exceeds 20 °/s, as the inhibitory
// burst neurons do (reciprocal innervation; Sylvestre & Cullen 1999). Learnt once per model:
//   m: per strand a full cubic in the horizontal and vertical components of P, fitted by least
//      squares to the static inverse (Listing's law) on a 7×7 grid over ±30° (CHOSEN: the
//      oculomotor range of the experiments; unreachable grid gazes are skipped), plus a linear
//      torsional term from fixations at ±2° of torsion in primary position. A linear map
//      (the gradient in primary position alone) lands 20° saccades 3° and 30° ones 9° short on
//      the idealized plant: the muscles' length–tension relation is far from linear.
//   τ: the plant's time constant: the time the eye takes to cover 63.2 % of a 10° horizontal
//      step when the innervation steps from m(0) to m(P(10°)), forward-simulated.
// The map is a property of the brain, not of the plant: learn it on one model and apply it to
// every pulley hypothesis, so that only the plant differs. It holds no velocity-dependent
// Listing correction: the torsion the eye shows after a movement between eccentric targets is
// the plant's doing.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "control/trajectory.hpp"
#include "plant/plant.hpp"

namespace strabo {

struct NeuralMap {
  /// Per strand: coefficients of [1, x, z, x², xz, z², x³, x²z, xz², z³, y] with (x, y, z) the
  /// rotation vector P in rad (head frame; y torsional).
  Eigen::MatrixXd C;
  double tau_s = 0;
  /// Static innervation m(P), clamped to [0, 1].
  std::vector<double> tonic(const Eigen::Vector3d& P) const;
  /// Unclamped m(P) and the Jacobian ∂m/∂P (strands × 3).
  Eigen::VectorXd value(const Eigen::Vector3d& P) const;
  Eigen::MatrixXd jacobian(const Eigen::Vector3d& P) const;
};

/// @throws Error if a learning fixation is unreachable.
NeuralMap learnNeuralMap(const Plant& plant);

/// The time constant (s) of the plant's response to an innervation step from a_from to a_to,
/// starting at rest at the equilibrium of a_from: the time to 63.2 % of the angular distance
/// to the equilibrium of a_to. @throws Error if the step does not reach 63.2 % within 1 s.
double plantStepTimeConstantS(const Plant& plant, const std::vector<double>& a_from,
                              const std::vector<double>& a_to);

/// The generator's innervation for one saccade: P0 → P1 with the main-sequence time course
/// of `course` (its progress s(t)).
class GeneratorDrive : public InnervationSource {
 public:
  /// `paused`: per strand, whether the inhibitory burst neurons silence it while the burst
  /// is faster than `pause_above_dps` (the movement's antagonists; Sylvestre & Cullen 1999).
  GeneratorDrive(const NeuralMap& map, const Eigen::Vector3d& P0, const Eigen::Vector3d& P1,
                 const SaccadeTrajectory& course, std::vector<bool> paused = {}, double pause_above_dps = 20.0);
  void innervationAt(double t_s, std::vector<double>& a) const override;
  std::vector<double> breakpoints() const override;
  /// The integrator's state and the burst (rad, rad/s) at t.
  Eigen::Vector3d command(double t_s) const;
  Eigen::Vector3d burst(double t_s) const;

 private:
  const NeuralMap& map_;
  Eigen::Vector3d P0_, dP_;
  const SaccadeTrajectory& course_;
  std::vector<bool> paused_;
  double pause_above_dps_;
};

}  // namespace strabo
