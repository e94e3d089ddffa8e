// A solid whose volume can be cut by planes: a closed triangle mesh (exact) or a voxel mask
// (partial-volume approximation). The strain method (dissertation §4.2) needs only two things
// from the tissue: the volume on one side of a cutting plane and its first moment.
#pragma once
#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/mesh.hpp"

namespace strabo::strain {

/// A cutting plane through `point_mm` with unit `normal`; "below" means normal·(x − point) < 0.
struct CutPlane {
  Eigen::Vector3d point_mm;
  Eigen::Vector3d normal;
};

/// Volume below one plane and its first moment ∫ x dV (mm^4), so a slab's centroid is the
/// difference of moments over the difference of volumes.
struct CutResult {
  double volume_mm3 = 0;
  Eigen::Vector3d moment_mm4 = Eigen::Vector3d::Zero();
  /// The cross-section in the plane: area and first moment ∫ x dA, so its centroid is
  /// area_moment_mm3 / area_mm2 (for voxels: the derivative of the volume ramp).
  double area_mm2 = 0;
  Eigen::Vector3d area_moment_mm3 = Eigen::Vector3d::Zero();
};

class Solid {
 public:
  /// From a closed, consistently oriented mesh. An inward-oriented mesh is flipped.
  /// @throws Error naming `name` if the mesh is not a closed manifold or has zero volume.
  static Solid fromMesh(TriangleMesh mesh, const std::string& name);

  /// From voxels: centres in world mm, the three voxel edge vectors (columns of the
  /// voxel→world affine, mm), one occupancy weight in [0, 1] per voxel.
  /// @throws Error naming `name` if there are no occupied voxels.
  static Solid fromVoxels(std::vector<Eigen::Vector3d> centers_mm, const Eigen::Matrix3d& edges_mm,
                          std::vector<double> weights, const std::string& name);

  bool isMesh() const { return is_mesh_; }
  const std::string& name() const { return name_; }
  const TriangleMesh& mesh() const { return mesh_; }
  double volume_mm3() const { return volume_; }

  /// Volume below each plane. For a mesh this is exact (triangles clipped, tetrahedra to a
  /// point on the plane so the cap contributes nothing). For voxels each voxel counts with the
  /// fraction of a linear ramp, across the voxel's rms extent along the normal, that lies below
  /// the plane (exact for planes parallel to voxel faces).
  std::vector<CutResult> cutBelow(const std::vector<CutPlane>& planes) const;

  /// Support function: max over the solid of n·(x − c), mm (n unit). For voxels the solid
  /// ends where its volume ramp ends (centre + half the ramp width), consistent with cutBelow.
  double extent(const Eigen::Vector3d& n, const Eigen::Vector3d& c_mm) const;

  /// Weighted sample points for a principal-axis estimate (area-weighted face centroids or
  /// occupied voxel centres).
  void principalAxis(Eigen::Vector3d* centroid_mm, Eigen::Vector3d* axis) const;

 private:
  Solid() = default;
  bool is_mesh_ = true;
  std::string name_;
  TriangleMesh mesh_;
  std::vector<Eigen::Vector3d> centers_;
  std::vector<double> weights_;
  Eigen::Matrix3d edges_ = Eigen::Matrix3d::Identity();
  double voxel_volume_ = 0;
  double volume_ = 0;
};

}  // namespace strabo::strain
