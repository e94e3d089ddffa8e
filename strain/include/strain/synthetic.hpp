// Synthetic generalized cylinders with known deformation, for the tests and the §4.3.2
// sensitivity study: closed tubes built from rings of points, and a mesh voxelizer to make
// binary masks of them.
#pragma once
#include <Eigen/Core>

#include <functional>
#include <vector>

#include "core/mesh.hpp"

namespace strabo::strain {

/// Closed mesh through a sequence of rings (each ring a closed polygon, all with the same
/// number of points, in the same rotational order); the end rings are capped by fans to their
/// centroids. The orientation is fixed afterwards so the volume is positive.
TriangleMesh tubeFromRings(const std::vector<std::vector<Eigen::Vector3d>>& rings);

/// A tube of circular (n_around-gon) cross-section around a centreline: center(s), tangent(s)
/// (unit) and radius(s) at n_along + 1 stations s ∈ [s0, s1].
TriangleMesh makeTube(const std::function<Eigen::Vector3d(double)>& center,
                      const std::function<Eigen::Vector3d(double)>& tangent,
                      const std::function<double(double)>& radius, double s0, double s1,
                      int n_around, int n_along);

/// Binary voxelization of a closed mesh on a grid with spacing h (mm), origin the grid's first
/// voxel centre; returns the centres of the voxels whose centre is inside (ray parity along z).
std::vector<Eigen::Vector3d> voxelizeMesh(const TriangleMesh& mesh, double h_mm,
                                          Eigen::Vector3d* origin_mm = nullptr,
                                          Eigen::Vector3i* dims = nullptr,
                                          std::vector<unsigned char>* grid = nullptr);

}  // namespace strabo::strain
