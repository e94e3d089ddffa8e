// Least-squares B-spline fit with thin-plate smoothness (dissertation Eqs 3.6–3.8; the
// dissertation solves it by SVD, here Cholesky or SVD, see below): the linear-algebra step shared
// by the orbit's template fit (fit.cpp, Algorithm 1 step 18) and the eyeball's B-spline surface
// (eyeball_bspline.cpp, Algorithm 2 step 4). Plain Eigen/Core here; the solvers live in the .cpp.
#pragma once
#include <Eigen/Core>

#include "core/bspline.hpp"

namespace strabo::recon {

/// The update D (n × 3) of control points P0 (n × 3) minimising
///   |A (P0 + D) − C|² + α Σ_xyz (P0 + D − P_ref)ᵀ K (P0 + D − P_ref) + β |D|²,
/// A: basis rows of the data's parameters (m × n), C: the data points (m × 3, mm), K: the
/// thin-plate matrix (n × n, BSplineSurface::thinPlateMatrix), α the smoothness weight
/// (dissertation: 0.05), β a Tikhonov weight that pins control points no data reaches (mm² per
/// control point). P_ref = nullptr: the thin plate acts on the update D itself (P_ref = P0).
/// Normal equations (AᵀA + αK + βI) D = Aᵀ(C − A P0) − αK(P0 − P_ref), solved as below.
/// @throws Error if the sizes disagree.
/// A surface's control points as an n × 3 matrix (row k = control point k), and back.
Eigen::MatrixXd controlMatrix(const BSplineSurface& surface);
void setControlMatrix(BSplineSurface& surface, const Eigen::MatrixXd& P);

Eigen::MatrixXd solveThinPlateUpdate(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C,
                                     const Eigen::MatrixXd& P0, const Eigen::MatrixXd& K,
                                     double alpha, double beta,
                                     const Eigen::MatrixXd* P_ref = nullptr);

/// The same from the data's normal-equation terms AtA = AᵀA (n × n) and AtR = Aᵀ(C − A P0)
/// (n × 3), for callers that accumulate them from sparse basis rows. Up to 128 control points
/// a Cholesky factorisation (the matrix is symmetric positive definite for β > 0; Eigen
/// JacobiSVD if it fails), BDCSVD above; in the SVDs singular values below 1e-12 are dropped.
/// @throws Error if the sizes disagree.
Eigen::MatrixXd solveThinPlateNormalEquations(const Eigen::MatrixXd& AtA,
                                              const Eigen::MatrixXd& AtR, const Eigen::MatrixXd& P0,
                                              const Eigen::MatrixXd& K, double alpha, double beta,
                                              const Eigen::MatrixXd* P_ref = nullptr);

}  // namespace strabo::recon
