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

#include "control/qp.hpp"
#include "core/rotation.hpp"
#include "plant/equilibrium.hpp"
#include "plant/mechanics.hpp"

namespace strabo {

enum class TorsionMode { Listing, Free, Fixed };

struct FixationTarget {
  double horizontal_deg = 0;  ///< eye-relative Fick, + = abduction
  double vertical_deg = 0;    ///< + = elevation
  TorsionMode torsion = TorsionMode::Listing;
  double torsion_deg = 0;  ///< Fick torsion for TorsionMode::Fixed
};

/// A target from its gaze and a torsion text: "listing", "free" or a Fick torsion in degrees.
/// @throws Error naming `option` if the text is none of these.
FixationTarget fixationTarget(double horizontal_deg, double vertical_deg,
                              const std::string& torsion, const std::string& option = "--torsion");

struct FixationOptions {
  double p_max_deg = 30.0;  ///< Eq 5.3: off-direction position where the tonic floor reaches 0
  bool use_tonic_floor = true;
  /// Eq 5.5's Δa (physiological pulleys): OL − GL innervation in a rectus's ON direction.
  /// CHOSEN 0.05: Collins et al. 1975 (Fig 5) show a nearly constant OL-over-GL offset, but
  /// its size was not in our sources; 0.05 is about half the tonic level.
  double layer_offset = 0.05;
  QpSolverOptions qp;  ///< the QP solver (Ipopt or the exact active set)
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

/// The unknowns of an innervation problem: one per muscle (its strands share it) or, with
/// physiological pulleys, one per strand (GL and OL innervated independently, Eq 5.5):
/// strand innervation = M · unknowns.
struct InnervationUnknowns {
  Eigen::MatrixXd M;
  std::vector<int> muscle;  ///< muscle index of each unknown
};
InnervationUnknowns innervationUnknowns(const OrbitMechanics& mech);
/// One unknown per muscle whatever the pulleys (the tonic set: both layers share it at rest).
InnervationUnknowns muscleUnknowns(const OrbitMechanics& mech);

/// Eq 5.5's layer constraints a_OL − a_GL ≥ offset for every rectus with an orbital layer
/// whose ON direction (unit (H, V), muscleOnDirections) has a positive component along any of
/// `directions` (degrees: the gaze; in motion also the heading to the target). The offset
/// ramps from 0 to `offset` over the first 2° along the ON direction (CHOSEN, against
/// chattering). Sets p.G, p.g_lb over the strand unknowns; no-op without physiological pulleys.
void addLayerConstraints(const Model& model, const std::vector<Eigen::Vector2d>& on,
                         const std::vector<Eigen::Vector2d>& directions, double offset,
                         QpProblem& p);

/// The tonic QP: min Σ (x − level)² s.t. A x + b = 0 (rows scaled to O(1)), 0 ≤ x ≤ 1.
QpProblem tonicProblem(const Eigen::MatrixXd& A, const Eigen::Vector3d& b, double level);

/// Effort of a strand innervation: Σ over strands of (area fraction)·a² — Σ_m a_m² when the
/// strands of each muscle share one value.
double fixationEffort(const Model& model, const std::vector<double>& strand_a);

/// Strand innervation from per-muscle values (every strand of a muscle gets its value).
std::vector<double> strandsFromMuscles(const Model& model, const std::vector<double>& muscle_a);

}  // namespace strabo
