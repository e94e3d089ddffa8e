// Loop subdivision surfaces (Loop 1987) and their least-squares fit to scattered points: the
// closed surface of the detailed eyeball (dissertation §3.5, Algorithm 2 step 5 and
// Algorithm 3). Plain Eigen/Core in this header; the sparse operators live in the .cpp.
//
// The surface is the limit of Loop subdivision of a closed triangle control mesh. It is
// represented for output and distance queries by the control mesh subdivided `levels` times
// with every vertex moved to its limit position (Loop's limit masks), so every vertex of that
// mesh lies exactly on the limit surface and the mesh is a fixed sparse linear map M of the
// control vertices: V = M X. (Between vertices the mesh is linear: chordal error ≈ e²/(8 R),
// 0.007 mm for 0.8 mm edges on a 12 mm globe.)
//
// Fit (our formulation of Algorithm 3, CHOSEN): the dissertation projects each vertex of the
// subdivision surface onto the plane of its three nearest data points and then smooths the
// mesh, for 10 iterations. We instead solve for the control vertices directly, by Gauss–Newton
// on a squared-distance energy with footpoints recomputed each iteration:
//   min_X  Σ_k [ (n_k·(B_k M X − p_k))² + w_pp |B_k M X − p_k|² ]  +  λ N/n_c Σ_i |L(X − X0)|_i²
// B_k: barycentric row of p_k's closest point on the current mesh, n_k its face normal,
// w_pp = 0.1 (a little point-to-point term, CHOSEN, keeps the normal equations definite along
// the tangents), L the umbrella Laplacian of the control mesh, X0 the initial control mesh
// (its limit surface is the least-squares fit to an ellipsoid), λ the smoothness weight (scaled
// by points/control vertices so it does not depend on the sampling density). The smoothness
// acts on the departure from the ellipsoid, not on X itself: the umbrella Laplacian of a sphere
// is not zero, and penalising it would shrink the globe (the same choice as the thin-plate term
// on the update in fit.cpp). Each iteration is one sparse SPD solve (Eigen SimplicialLDLT,
// 3 n_c unknowns).
#pragma once
#include <Eigen/Core>

#include <memory>
#include <vector>

#include "core/mesh.hpp"
#include "eyeball.hpp"

namespace strabo::recon {

/// One step of Loop subdivision of a closed triangle mesh (every edge shared by two faces):
/// odd (edge) vertices 3/8 (a + b) + 1/8 (c + d); even vertices (1 − n β_n) v + β_n Σ
/// neighbours with β_n = (5/8 − (3/8 + cos(2π/n)/4)²)/n (Loop 1987). New vertices follow the
/// old ones (edge vertices in first-seen order); every face is split 1-to-4, orientation kept.
/// @throws Error if the mesh is not a closed manifold.
TriangleMesh loopSubdivide(const TriangleMesh& mesh);

/// Limit positions of the vertices of a closed mesh: (1 − n χ_n) v + χ_n Σ neighbours,
/// χ_n = 1 / (n + 3 / (8 β_n)) (for valence 6: ½ v + 1/12 Σ, the quartic box spline's value).
/// @throws Error if the mesh is not a closed manifold.
std::vector<Eigen::Vector3d> loopLimitPositions(const TriangleMesh& mesh);

/// Unit icosphere: the icosahedron split 1-to-4 `levels` times, vertices on the unit sphere,
/// CCW outward (levels 0..7: 12, 42, 162, 642, ... vertices). @throws Error on levels out of range.
TriangleMesh unitIcosphere(int levels);

/// Closest points on a fixed triangle mesh (uniform grid over the vertices; the candidate faces
/// of a query are those around its nearest vertices). Exact for a query whose closest point
/// lies on a face incident to one of the `ring` nearest-vertex neighbourhoods — true for
/// queries within about one edge length of a smooth, fine mesh, which is how it is used.
class MeshClosestPoint {
 public:
  explicit MeshClosestPoint(const TriangleMesh& mesh);
  ~MeshClosestPoint();
  MeshClosestPoint(const MeshClosestPoint&) = delete;
  MeshClosestPoint& operator=(const MeshClosestPoint&) = delete;
  struct Hit {
    int face = -1;
    Eigen::Vector3d bary = Eigen::Vector3d::Zero();  ///< weights of the face's three vertices
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
    double distance = 0;
  };
  Hit closest(const Eigen::Vector3d& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct LoopFitOptions {
  int control_levels = 2;       ///< control mesh = icosphere of this level (2: 162 vertices, edges ≈ 3.3 mm on a 12 mm globe)
  int subdivision_levels = 2;   ///< Loop steps to the evaluation mesh (2: 2562 vertices, edges ≈ 0.8 mm)
  double smoothness = 0.02;     ///< λ (see the header comment)
  int iterations = 10;          ///< Gauss–Newton rounds (the dissertation's 10 iterations)
};

struct LoopFit {
  TriangleMesh control;          ///< fitted control mesh, mm
  TriangleMesh surface;          ///< limit-position mesh (what is written out), mm, CCW outward
  double rms_mm = 0;             ///< RMS distance of the points to `surface`
  double max_mm = 0;             ///< largest point-to-surface distance
  double initial_rms_mm = 0;     ///< RMS of the points to the initial (ellipsoid) limit surface
  int iterations = 0;
};

/// Fits a Loop subdivision surface to `points` starting from `init` (see the header comment).
/// @throws Error on fewer than 20 points, a non-finite point, or invalid options.
LoopFit fitLoopSurface(const std::vector<Eigen::Vector3d>& points, const Ellipsoid& init,
                       const LoopFitOptions& options = {});

}  // namespace strabo::recon
