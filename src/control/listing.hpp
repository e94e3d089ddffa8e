// The Listing's-law experiment (Tweed & Vilis 1990; Raphan 1998; Quaia & Optican 1998): saccades
// under the commutative generator (generator.hpp) from primary position to each target of a
// gaze grid, plus vertical saccades across the grid at every horizontal eccentricity and
// horizontal saccades at every vertical eccentricity; and the same grid held statically with
// least-effort (free) torsion. Reported:
//  - plane_thickness_deg: SD of the rotation vectors' torsional component (listingTorsionDeg)
//    at the movement ends (the fitted-plane offset removed: SD about the mean);
//  - max_listing_torsion_deg: max |torsional component| at the ends (and during the movements);
//  - tilt ratios ("half-angle rule"): the angular-velocity axis of a vertical movement at
//    horizontal eccentricity θ tilts by φ about the head's vertical axis (and of a horizontal
//    movement at vertical eccentricity about the head's interaural axis); tilt ratio = the
//    least-squares slope of φ on θ (with an intercept, reported as the tilt offset: a tilt
//    shared by every eccentricity is not the half-angle rule's). Listing's law needs 0.5,
//    head-fixed pulling directions give 0, pulling directions turning fully with the eye 1.
// The velocity axis of a movement is the speed-weighted mean over the samples faster than half
// its peak; θ is the line of sight's azimuth (vertical movements) or elevation (horizontal
// movements), head frame, at the same samples.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <string>
#include <vector>

#include "core/json.hpp"
#include "core/rotation.hpp"
#include "plant/plant.hpp"

namespace strabo {

struct NeuralMap;

struct ListingOptions {
  int n_horizontal = 5;   ///< grid columns
  int n_vertical = 5;     ///< grid rows
  double range_deg = 20;  ///< grid spans ±range in eye-relative Fick H and V
};

struct ListingMovement {
  std::string kind;  ///< "from-primary", "vertical", "horizontal"
  Eigen::Vector2d from = Eigen::Vector2d::Zero(), to = Eigen::Vector2d::Zero();  ///< Fick H,V deg
  FickAngles end;
  double end_listing_torsion_deg = 0;
  double end_error_deg = 0;  ///< end orientation vs Listing's orientation of the target
  double peak_velocity_dps = 0;
  /// The main sequence's peak (MainSequence::peakVelocityDps) for the requested amplitude
  /// (the angle between Listing's orientations of the two gazes).
  double main_sequence_peak_dps = 0;
  double max_listing_torsion_deg = 0;  ///< during the movement
  double eccentricity_deg = 0;         ///< θ (vertical/horizontal movements only)
  double axis_tilt_deg = 0;            ///< φ
  std::string failure;                 ///< non-empty if the simulation failed (then excluded)
};

struct ListingStaticPoint {
  Eigen::Vector2d gaze = Eigen::Vector2d::Zero();
  double listing_torsion_deg = 0;  ///< of the least-effort (free-torsion) fixation
};

struct ListingSummary {
  double plane_thickness_deg = 0;
  double max_listing_torsion_deg = 0;
  double tilt_ratio_horizontal = 0;       ///< vertical movements at horizontal eccentricities
  double tilt_ratio_vertical = 0;         ///< horizontal movements at vertical eccentricities
  double tilt_offset_horizontal_deg = 0;  ///< the fits' intercepts (tilt at θ = 0)
  double tilt_offset_vertical_deg = 0;
};

struct ListingResult {
  std::vector<ListingMovement> movements;
  ListingSummary dynamic;  ///< movement ends; max torsion also during the movements
  double max_transient_torsion_deg = 0;
  /// Landing: end orientation vs Listing's orientation of the target, largest and mean.
  double max_end_error_deg = 0, mean_end_error_deg = 0;
  /// Peak velocity over the main sequence's for the requested amplitude, lowest and highest.
  double min_peak_ratio = 0, max_peak_ratio = 0;
  int failed_movements = 0;  ///< excluded from the summaries (see ListingMovement::failure)
  std::vector<ListingStaticPoint> statics;
  ListingSummary statics_summary;  ///< tilts from successive least-effort fixations
};

/// One movement between two gazes (eye-relative Fick H,V deg): the sampled trajectory.
using MovementRunner = std::function<std::vector<TrajectorySample>(const Eigen::Vector2d& from,
                                                                   const Eigen::Vector2d& to)>;

/// Velocity-axis tilt φ (deg) and eccentricity θ (deg) of one movement (see above);
/// vertical = a vertical movement (tilt about the head's vertical axis). Returns false if the
/// movement has no sample faster than 1 °/s.
bool velocityAxisTilt(const std::vector<TrajectorySample>& samples, bool vertical, double& tilt_deg,
                      double& eccentricity_deg);

/// Least-squares slope of tilt on eccentricity, with an intercept (0 for fewer than two
/// distinct eccentricities).
double tiltRatio(const std::vector<double>& eccentricity_deg, const std::vector<double>& tilt_deg);
/// The same fit's intercept (deg).
double tiltOffsetDeg(const std::vector<double>& eccentricity_deg,
                     const std::vector<double>& tilt_deg);

/// The dynamic part of the experiment with any movement source (the real plant, or a
/// kinematic plant in tests). @throws Error for a grid smaller than 2×2.
ListingResult runListingMovements(const MovementRunner& run, EyeSide eye,
                                  const ListingOptions& options);

/// Adds the static least-effort part (free-torsion fixations over the same grid).
void addStaticListing(const OrbitMechanics& mech, const ListingOptions& options,
                      ListingResult& result);

/// JSON of a summary: plane_thickness_deg, max_listing_torsion_deg, half_angle.{tilt_ratio_*}.
Json listingSummaryJson(const ListingSummary& s);
/// JSON of the whole result: "dynamic" (generator saccades) and "static" (least effort) with
/// their summaries and per-target tables.
Json listingResultJson(const ListingResult& r);

/// Movement runner for a plant driven by the commutative generator with `map`.
MovementRunner generatorRunner(const Plant& plant, const NeuralMap& map, double settle_s = 0.1);

}  // namespace strabo
