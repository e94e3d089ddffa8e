// The detailed-eyeball pipeline (dissertation §3.5, Algorithm 2) from two T2 stacks, and its
// writer: segment both stacks, register the sagittal points onto the coronal ones (ICP), fit
// an ellipsoid to the merged points, then a Loop subdivision surface initialised from it
// (Algorithm 3, subdivision.hpp). Used by `strabo eyeball`.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "eyeball.hpp"
#include "subdivision.hpp"
#include "volume/volume.hpp"

namespace strabo::recon {

struct EyeballOptions {
  EyeballSegmentationOptions segmentation;
  IcpOptions icp;
  LoopFitOptions loop;
  bool subdivision = true;  ///< false: stop at the ellipsoid (the written surface is the ellipsoid mesh)
};

struct EyeballReconstruction {
  EyeballSegmentation coronal, sagittal;     ///< boundary points in each stack's world mm
  IcpResult icp;                             ///< coronal ≈ R · sagittal + t
  std::vector<Eigen::Vector3d> merged;       ///< coronal points + registered sagittal points
  Ellipsoid ellipsoid;                       ///< fitted to `merged`
  bool has_subdivision = false;
  LoopFit loop;                              ///< if has_subdivision
  TriangleMesh surface;                      ///< the written surface: loop.surface or the ellipsoid's
};

/// Runs Algorithm 2 on a coronal and a sagittal T2 stack (any orientation; both in the same
/// scanner world frame, RAS mm). `progress(done, total)` after each stage.
/// @throws Error (naming the stack) if a stack cannot be segmented, ICP finds too few pairs, or a
/// fit fails.
EyeballReconstruction reconstructEyeball(const Volume& coronal, const Volume& sagittal, const EyeballOptions& options,
                                         const std::function<void(int, int)>& progress = {});

/// Writes DIR/eyeball.json and DIR/eyeball.obj (the surface, closed, world mm; with the Loop fit
/// also DIR/eyeball_control.obj, its control mesh). Creates DIR if needed; every file atomic,
/// eyeball.json last. `inputs` are recorded in the JSON. @throws Error on a write failure.
void writeEyeball(const std::string& dir, const EyeballReconstruction& rec, const EyeballOptions& options,
                  const std::string& coronal_input, const std::string& sagittal_input);

}  // namespace strabo::recon
