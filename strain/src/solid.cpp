#include "strain/solid.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "core/log.hpp"

namespace strabo::strain {

Solid Solid::fromMesh(TriangleMesh mesh, const std::string& name) {
  std::string why;
  if (!isClosedManifold(mesh, &why))
    throw Error("mesh '" + name + "' is not a closed, consistently oriented surface: " + why +
                " (the strain method needs the enclosed volume)");
  double v = meshVolume(mesh);
  if (!(std::abs(v) > 0)) throw Error("mesh '" + name + "' encloses zero volume");
  if (v < 0) {
    logWarning("mesh '" + name + "' has inward-facing triangles; flipping its orientation");
    for (auto& f : mesh.faces) std::swap(f[1], f[2]);
    v = -v;
  }
  Solid s;
  s.is_mesh_ = true;
  s.name_ = name;
  s.volume_ = v;
  s.mesh_ = std::move(mesh);
  return s;
}

Solid Solid::fromVoxels(std::vector<Eigen::Vector3d> centers_mm, const Eigen::Matrix3d& edges_mm,
                        std::vector<double> weights, const std::string& name) {
  if (centers_mm.empty() || centers_mm.size() != weights.size())
    throw Error("mask '" + name + "' has no voxels inside the tissue");
  Solid s;
  s.is_mesh_ = false;
  s.name_ = name;
  s.edges_ = edges_mm;
  s.voxel_volume_ = std::abs(edges_mm.determinant());
  double total = 0;
  for (double w : weights) total += w;
  if (!(total > 0) || !(s.voxel_volume_ > 0))
    throw Error("mask '" + name + "' has no voxels inside the tissue");
  s.volume_ = total * s.voxel_volume_;
  s.centers_ = std::move(centers_mm);
  s.weights_ = std::move(weights);
  return s;
}

std::vector<CutResult> Solid::cutBelow(const std::vector<CutPlane>& planes) const {
  std::vector<CutResult> out(planes.size());
  if (!is_mesh_) {
    for (size_t k = 0; k < planes.size(); ++k) {
      const Eigen::Vector3d& n = planes[k].normal;
      const Eigen::Vector3d hn = edges_.transpose() * n;
      const double w = std::max(1e-12, hn.norm());  // rms-matched ramp width
      const double c0 = n.dot(planes[k].point_mm);
      double vol = 0, area = 0;
      Eigen::Vector3d mom = Eigen::Vector3d::Zero(), amom = Eigen::Vector3d::Zero();
      for (size_t i = 0; i < centers_.size(); ++i) {
        const double d = n.dot(centers_[i]) - c0;
        const double f = std::clamp(0.5 - d / w, 0.0, 1.0);
        if (d > 2 * w) continue;
        vol += f * weights_[i];
        mom += (f * weights_[i]) * centers_[i];
        // Cross-section by a triangular kernel two ramp widths wide (averages more voxels
        // than the ramp's derivative; chosen for smoother centroids on 0.5 mm masks).
        const double kw = std::max(0.0, 1.0 - std::abs(d) / (2 * w)) / (2 * w);
        if (kw > 0) {
          area += weights_[i] * kw;
          amom += (weights_[i] * kw) * centers_[i];
        }
      }
      out[k].volume_mm3 = vol * voxel_volume_;
      out[k].moment_mm4 = mom * voxel_volume_;
      out[k].area_mm2 = area * voxel_volume_;
      out[k].area_moment_mm3 = amom * voxel_volume_;
    }
    return out;
  }
  const auto& V = mesh_.vertices;
  std::vector<double> dist(V.size());
  for (size_t k = 0; k < planes.size(); ++k) {
    const Eigen::Vector3d& c = planes[k].point_mm;
    const Eigen::Vector3d& n = planes[k].normal;
    for (size_t i = 0; i < V.size(); ++i) dist[i] = n.dot(V[i] - c);
    double six_vol = 0;
    Eigen::Vector3d mom24 = Eigen::Vector3d::Zero();  // Σ 6V * (a+b+d) (relative to c)
    double area2 = 0;                                 // Σ 2 * signed cap-triangle area
    Eigen::Vector3d amom6 = Eigen::Vector3d::Zero();  // Σ 2A * (A+B) (relative to c)
    auto capEdge = [&](const Eigen::Vector3d& A, const Eigen::Vector3d& B) {
      const double a2 = n.dot(A.cross(B));
      area2 += a2;
      amom6 += a2 * (A + B);
    };
    auto tet = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& d) {
      const double s6 = a.dot(b.cross(d));
      six_vol += s6;
      mom24 += s6 * (a + b + d);
    };
    for (const auto& f : mesh_.faces) {
      const double d0 = dist[f[0]], d1 = dist[f[1]], d2 = dist[f[2]];
      const int inside = (d0 < 0) + (d1 < 0) + (d2 < 0);
      if (inside == 0) continue;
      const Eigen::Vector3d a = V[f[0]] - c, b = V[f[1]] - c, e = V[f[2]] - c;
      if (inside == 3) {
        tet(a, b, e);
        continue;
      }
      // Rotate so the lone vertex (inside if inside==1, outside if inside==2) is first.
      const Eigen::Vector3d* p[3] = {&a, &b, &e};
      const double dd[3] = {d0, d1, d2};
      int lone = 0;
      for (int j = 0; j < 3; ++j)
        if ((dd[j] < 0) == (inside == 1)) lone = j;
      const int j1 = (lone + 1) % 3, j2 = (lone + 2) % 3;
      const Eigen::Vector3d& P0 = *p[lone];
      const Eigen::Vector3d& P1 = *p[j1];
      const Eigen::Vector3d& P2 = *p[j2];
      const double t1 = dd[lone] / (dd[lone] - dd[j1]);
      const double t2 = dd[lone] / (dd[lone] - dd[j2]);
      const Eigen::Vector3d Q1 = P0 + t1 * (P1 - P0);
      const Eigen::Vector3d Q2 = P0 + t2 * (P2 - P0);
      if (inside == 1) {
        tet(P0, Q1, Q2);
        capEdge(Q1, Q2);
      } else {
        tet(Q1, P1, P2);
        tet(Q1, P2, Q2);
        capEdge(Q2, Q1);
      }
    }
    out[k].volume_mm3 = six_vol / 6.0;
    // Tet (0, a, b, d): volume s6/6, centroid (a+b+d)/4 relative to c.
    out[k].moment_mm4 = mom24 / 24.0 + out[k].volume_mm3 * c;
    // Cap triangles (c, A, B): area a2/2, centroid (A+B)/3; the sign is common to all.
    const double sgn = area2 < 0 ? -1.0 : 1.0;
    out[k].area_mm2 = sgn * area2 / 2.0;
    out[k].area_moment_mm3 = sgn * (amom6 / 6.0) + out[k].area_mm2 * c;
  }
  return out;
}

double Solid::extent(const Eigen::Vector3d& n, const Eigen::Vector3d& c) const {
  double m = -std::numeric_limits<double>::infinity();
  if (is_mesh_) {
    for (const auto& x : mesh_.vertices) m = std::max(m, n.dot(x - c));
    return m;
  }
  for (const auto& x : centers_) m = std::max(m, n.dot(x - c));
  return m + 0.5 * (edges_.transpose() * n).norm();
}

void Solid::principalAxis(Eigen::Vector3d* centroid_mm, Eigen::Vector3d* axis) const {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double wsum = 0;
  auto add = [&](const Eigen::Vector3d& x, double w) {
    wsum += w;
    mean += w * x;
    cov += w * x * x.transpose();
  };
  if (is_mesh_) {
    for (const auto& f : mesh_.faces) {
      const auto& a = mesh_.vertices[f[0]];
      const auto& b = mesh_.vertices[f[1]];
      const auto& d = mesh_.vertices[f[2]];
      add((a + b + d) / 3.0, 0.5 * (b - a).cross(d - a).norm());
    }
  } else {
    for (size_t i = 0; i < centers_.size(); ++i) add(centers_[i], weights_[i]);
  }
  mean /= wsum;
  cov = cov / wsum - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  *centroid_mm = mean;
  *axis = es.eigenvectors().col(2).normalized();
}

}  // namespace strabo::strain
