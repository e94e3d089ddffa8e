// Strands from a fitted muscle surface, Method One of the dissertation (§3.4.4, "Model strands
// on the surface"): n_s strands at fixed around-parameter u = i/n_s, each an open cubic
// B-spline curve fitted by least squares (Eq 3.12) to dense surface samples along the muscle.
#pragma once
#include <vector>

#include "core/bspline.hpp"

namespace strabo::recon {

struct SurfaceStrands {
  std::vector<BSplineCurve> curves;  ///< world mm, from the origin end (v = 0) to the insertion end
  std::vector<double> rms_mm;        ///< RMS distance of each strand's surface samples to its curve
  double rms_all_mm = 0;             ///< RMS over all strands
};

/// Method One. n_strands ≥ 1; n_control ≥ 4 (the dissertation: 8 for the recti and IO, 18 for
/// the SO); `samples` surface points per strand (≥ 2 n_control). Parameters of the samples are
/// corrected by closest-point projection on the curve (5 rounds) after a chord-length start.
/// @throws Error on invalid counts.
SurfaceStrands strandsOnSurface(const BSplineSurface& surface, int n_strands, int n_control, int samples = 80);

}  // namespace strabo::recon
