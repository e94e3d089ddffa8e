// The ranges of the options the command line and the Python module both take, in one place:
// the CLI's validators (cli::finiteIn) and the Python functions' checks (requireIn) read these,
// so the two edges accept the same values and say the same range.
#pragma once
#include <string>

namespace strabo::api {

/// A closed interval [lo, hi], or (lo, hi] with open_low.
struct Range {
  double lo = 0, hi = 0;
  bool open_low = false;
  bool contains(double x) const { return x <= hi && (open_low ? x > lo : x >= lo); }
  std::string text() const;  ///< "(0, 40]"
};

/// @throws Error "NAME must be in RANGE UNIT, got X" unless `range` contains x (NaN never).
void requireIn(const Range& range, double x, const std::string& name, const std::string& unit = "");

namespace limits {
// The abducens drive's motoneuron sensitivities (spikes/s per deg, per deg/s). CHOSEN bounds,
// wide around the dissertation's fit (k 4.2, r 5.0; Wei 2011 §5.4.1) and the monkey abducens
// position sensitivity of ~6 spikes/s per deg (docs/reference/anatomy.md §6).
inline constexpr Range abducens_k{0, 100, true};
inline constexpr Range abducens_r{0, 100};
inline constexpr Range integrator_accuracy{1e-12, 1e-2};  ///< Simbody RK-Merson's accuracy
// The three-step test: the side gaze of step 2 and the head tilt of step 3 (deg), and the prism
// resolution (prism dioptres) below which a step is equivocal.
inline constexpr Range three_step_gaze_deg{0, 40, true};
inline constexpr Range three_step_tilt_deg{0, 60, true};
inline constexpr Range three_step_resolution_pd{0, 10};
}  // namespace limits

}  // namespace strabo::api
