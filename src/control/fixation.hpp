// Static inverse problem (Wei 2011 §5.3.2, Eq 5.3): the innervations that hold the eye at a
// target orientation with least effort,
//   minimise Σ a_m²  subject to  torque balance on the globe at the target
//   (idealized pulleys are then in equilibrium by geometry),  a0_m·c_p(p_m) <= a_m <= 1,
// with one innervation per muscle (GL and OL equal, §5.4). The achieved orientation is the
// forward equilibrium of the solved innervations, never the target copied back.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/rotation.hpp"
#include "plant/equilibrium.hpp"
#include "plant/mechanics.hpp"

namespace strabo {

enum class TorsionMode { Listing, Free, Fixed };

struct FixationTarget {
  double horizontal_deg = 0;  ///< eye-relative Fick, + = abduction
  double vertical_deg = 0;    ///< + = elevation
  TorsionMode torsion = TorsionMode::Listing;
  double torsion_deg = 0;     ///< Fick torsion for TorsionMode::Fixed
};

struct FixationOptions {
  double p_max_deg = 30.0;  ///< Eq 5.3: off-direction position where the tonic floor reaches 0
  bool use_tonic_floor = true;
};

struct FixationResult {
  Eigen::Quaterniond target_q = Eigen::Quaterniond::Identity();
  std::vector<double> muscle_innervation;  ///< Model::muscles order
  std::vector<double> strand_innervation;  ///< Model::strandNames() order
  std::vector<double> lower_bound;         ///< per muscle, a0·c_p
  EquilibriumResult achieved;              ///< forward equilibrium of the solution
  double error_deg = 0;                    ///< angle between achieved and target orientation
  bool converged = false;
  int iterations = 0;
};

/// Gaze direction in which each muscle pulls the eye from primary position (unit (H, V) in
/// eye-relative Fick degrees), derived from its moment arm: its "on" direction.
std::vector<Eigen::Vector2d> muscleOnDirections(const OrbitMechanics& mech);

/// @throws Error if the target is unreachable (no innervation in bounds balances the globe),
/// naming the gaze, or if the forward equilibrium does not converge.
FixationResult solveFixation(const OrbitMechanics& mech, const FixationTarget& target,
                             const FixationOptions& options = {});

/// Tonic innervation: the per-muscle set closest (least squares) to a uniform `level` that
/// holds the eye in primary position, a in [0, 1]. @throws Error if infeasible.
std::vector<double> solveTonicInnervation(const OrbitMechanics& mech, double level);

/// Strand innervation from per-muscle values (every strand of a muscle gets its value).
std::vector<double> strandsFromMuscles(const Model& model, const std::vector<double>& muscle_a);

}  // namespace strabo
