// The whole reconstruction of one orbit: edges, globe, automatic initial registration,
// Algorithm 1 for every structure, and the writer of DIR/orbit.json, DIR/meshes/<NAME>.obj and
// DIR/overlay_*.png.
#pragma once
#include <Eigen/Core>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "edges.hpp"
#include "fit.hpp"
#include "globe.hpp"
#include "orbit.hpp"
#include "volume/volume.hpp"

namespace strabo::recon {

struct ReconstructOptions {
  EyeSide eye = EyeSide::Right;
  std::optional<Eigen::Vector3d> globe_center_hint_mm;  ///< world RAS mm
  /// Estimate the orbit's orientation about the globe centre (±10°) from the image; otherwise
  /// the head axes are the world axes.
  bool estimate_rotation = true;
  FitParams fit;
};

struct Reconstruction {
  OrbitSurfaces orbit;                       ///< fitted, world mm
  OrbitSurfaces initial;                     ///< registered template, world mm
  GlobeFit globe;
  std::vector<StructureFitResult> fits;      ///< orbit.names order
  SliceStack stack;
};

/// Reconstructs one orbit. `progress(done, total)` is called after each stage if given.
/// Registration: translation to the fitted globe centre, uniform scale by the globe radius
/// ratio, and (estimate_rotation) the rotation about the globe centre within ±10° of the
/// world RAS axes that maximises the template's fat/structure contrast.
/// @throws Error if the globe or a structure cannot be found.
Reconstruction reconstruct(const Volume& volume, const ReconstructOptions& options,
                           const std::function<void(int, int)>& progress = {});

/// Writes orbit.json, meshes/<NAME>.obj (closed, world mm) and overlay_<slice>.png for every
/// slice a structure crosses. Creates `dir` and `dir/meshes` if needed. Every file is written
/// atomically. @throws Error on a write failure.
void writeReconstruction(const std::string& dir, const Volume& volume, const Reconstruction& rec);

/// Largest area (mm²) of the ring curves S(·, v), v ∈ [0, 1] (41 rings, 64 points each).
double maxCrossSection_mm2(const BSplineSurface& s);

/// Centroids of the ring curves S(·, v) at n values of v, in world mm.
std::vector<Eigen::Vector3d> centroidPath(const BSplineSurface& s, int n = 21);

}  // namespace strabo::recon
