#include "volume/volume.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.hpp"

namespace strabo {

Eigen::Vector3d Volume::worldFromVoxel(const Eigen::Vector3d& ijk) const {
  return voxel_to_world.topLeftCorner<3, 3>() * ijk + voxel_to_world.topRightCorner<3, 1>();
}

Eigen::Vector3d Volume::voxelFromWorld(const Eigen::Vector3d& p_mm) const {
  // The inverse of the 3×3 part is kept per thread for the last matrix seen: reconstruction
  // calls this millions of times on one volume, and a full-pivoting LU decomposition and solve
  // per call were most of its time (Colin27: 63 % of the CPU). thread_local keeps it free of
  // races under OpenMP; comparing the 4×4 coefficient by coefficient (exactly; a NaN never
  // matches, so such a matrix is decomposed on every call) detects a changed voxel_to_world. The
  // product with the inverse differs from the LU solve by rounding only (~1e-16 relative).
  struct Cache {
    Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
    Eigen::Matrix3d inverse = Eigen::Matrix3d::Zero();
    bool valid = false, invertible = false;
  };
  thread_local Cache cache;
  if (!cache.valid || cache.m != voxel_to_world) {
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(voxel_to_world.topLeftCorner<3, 3>());
    cache.m = voxel_to_world;
    cache.invertible = lu.isInvertible();
    if (cache.invertible) cache.inverse = lu.inverse();
    cache.valid = true;
  }
  if (!cache.invertible) throw Error("volume: voxel_to_world is singular");
  return cache.inverse * (p_mm - voxel_to_world.topRightCorner<3, 1>());
}

Eigen::Vector3d Volume::spacing_mm() const {
  return voxel_to_world.topLeftCorner<3, 3>().colwise().norm().transpose();
}

double Volume::sampleVoxel(const Eigen::Vector3d& ijk, double outside) const {
  // Points within 1e-6 voxel of the boundary (round-off of world ↔ voxel) count as inside.
  constexpr double eps = 1e-6;
  if (!(ijk.x() >= -eps && ijk.y() >= -eps && ijk.z() >= -eps && ijk.x() <= nx - 1 + eps &&
        ijk.y() <= ny - 1 + eps && ijk.z() <= nz - 1 + eps))
    return outside;
  const double x = std::clamp(ijk.x(), 0.0, nx - 1.0), y = std::clamp(ijk.y(), 0.0, ny - 1.0),
               z = std::clamp(ijk.z(), 0.0, nz - 1.0);
  if (!(x >= 0 && y >= 0 && z >= 0 && x <= nx - 1 && y <= ny - 1 && z <= nz - 1)) return outside;
  const int i = std::min(static_cast<int>(x), std::max(nx - 2, 0));
  const int j = std::min(static_cast<int>(y), std::max(ny - 2, 0));
  const int k = std::min(static_cast<int>(z), std::max(nz - 2, 0));
  const double fx = x - i, fy = y - j, fz = z - k;
  auto v = [&](int a, int b, int c) -> double {
    return at(std::min(i + a, nx - 1), std::min(j + b, ny - 1), std::min(k + c, nz - 1));
  };
  const double c00 = v(0, 0, 0) * (1 - fx) + v(1, 0, 0) * fx;
  const double c10 = v(0, 1, 0) * (1 - fx) + v(1, 1, 0) * fx;
  const double c01 = v(0, 0, 1) * (1 - fx) + v(1, 0, 1) * fx;
  const double c11 = v(0, 1, 1) * (1 - fx) + v(1, 1, 1) * fx;
  const double c0 = c00 * (1 - fy) + c10 * fy, c1 = c01 * (1 - fy) + c11 * fy;
  return c0 * (1 - fz) + c1 * fz;
}

double Volume::sampleWorld(const Eigen::Vector3d& p_mm, double outside) const {
  return sampleVoxel(voxelFromWorld(p_mm), outside);
}

Volume readVolume(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return readDicomSeries(path);
  return readNifti(path);
}

}  // namespace strabo
