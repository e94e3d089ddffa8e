// Plane sections of B-spline cylinders and polygon rasterisation: the cross-sections drawn in
// overlays, the phantom's ground-truth labels, and per-slice Dice.
#pragma once
#include <Eigen/Core>

#include <vector>

#include "core/bspline.hpp"

namespace strabo::recon {

/// Closed contours where the plane {x : (x − origin)·normal = 0} cuts the surface: for each of
/// n_around u-samples the crossings of S(u, ·) with the plane are found (v sampled at
/// n_along steps, refined by bisection). If every u-sample has the same number c ≥ 1 of
/// crossings, c contours are returned (ordered by u); otherwise (the plane cuts through an end
/// of the tube) none.
/// Surface points on an n_around × n_along (u, v) grid, for repeated sectioning.
struct SurfaceSamples {
  int n_around = 0, n_along = 0;
  std::vector<Eigen::Vector3d> points;  ///< index i + n_around * j
};
SurfaceSamples sampleSurface(const BSplineSurface& surface, int n_around = 64, int n_along = 240);

/// As below, from precomputed samples; crossings are interpolated linearly between v-samples.
std::vector<std::vector<Eigen::Vector3d>> sectionContours(const SurfaceSamples& samples,
                                                          const Eigen::Vector3d& origin,
                                                          const Eigen::Vector3d& normal);

std::vector<std::vector<Eigen::Vector3d>> sectionContours(const BSplineSurface& surface,
                                                          const Eigen::Vector3d& origin,
                                                          const Eigen::Vector3d& normal,
                                                          int n_around = 64, int n_along = 160);

/// Area (mm²) of a closed planar 3-D polygon: |½ Σ p_i × p_{i+1}|.
double polygonArea(const std::vector<Eigen::Vector3d>& polygon);

/// Even–odd scanline fill of 2-D polygons (vertex coordinates in pixels, pixel centres at
/// integer coordinates) into a width × height mask (row-major, 1 = inside).
void fillPolygons(const std::vector<std::vector<Eigen::Vector2d>>& polygons, int width, int height,
                  std::vector<unsigned char>& mask);

/// Dice coefficient 2|A∩B| / (|A| + |B|) of two masks of equal size; 1 if both are empty.
double dice(const std::vector<unsigned char>& a, const std::vector<unsigned char>& b);

}  // namespace strabo::recon
