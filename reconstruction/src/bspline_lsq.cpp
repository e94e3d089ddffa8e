// Least squares + thin plate by SVD (Eqs 3.6–3.8). See bspline_lsq.hpp.
#include "bspline_lsq.hpp"

#include <Eigen/Dense>

#include <string>

#include "core/error.hpp"

namespace strabo::recon {

Eigen::MatrixXd controlMatrix(const BSplineSurface& surface) {
  const auto& cp = surface.controlPoints();
  Eigen::MatrixXd P(static_cast<Eigen::Index>(cp.size()), 3);
  for (size_t k = 0; k < cp.size(); ++k) P.row(static_cast<Eigen::Index>(k)) = cp[k].transpose();
  return P;
}

void setControlMatrix(BSplineSurface& surface, const Eigen::MatrixXd& P) {
  std::vector<Eigen::Vector3d> cp(static_cast<size_t>(P.rows()));
  for (Eigen::Index k = 0; k < P.rows(); ++k) cp[static_cast<size_t>(k)] = P.row(k).transpose();
  surface.setControlPoints(std::move(cp));
}

Eigen::MatrixXd solveThinPlateUpdate(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C,
                                     const Eigen::MatrixXd& P0, const Eigen::MatrixXd& K,
                                     double alpha, double beta, const Eigen::MatrixXd* P_ref) {
  if (A.cols() != P0.rows() || C.rows() != A.rows() || C.cols() != P0.cols())
    throw Error("solveThinPlateUpdate: inconsistent sizes (A " + std::to_string(A.rows()) + " x " +
                std::to_string(A.cols()) + ", C " + std::to_string(C.rows()) + " x " +
                std::to_string(C.cols()) + ", " + std::to_string(P0.rows()) + " control points)");
  return solveThinPlateNormalEquations(A.transpose() * A, A.transpose() * (C - A * P0), P0, K,
                                       alpha, beta, P_ref);
}

Eigen::MatrixXd solveThinPlateNormalEquations(const Eigen::MatrixXd& AtA,
                                              const Eigen::MatrixXd& AtR, const Eigen::MatrixXd& P0,
                                              const Eigen::MatrixXd& K, double alpha, double beta,
                                              const Eigen::MatrixXd* P_ref) {
  const Eigen::Index n = P0.rows();
  if (AtA.rows() != n || AtA.cols() != n || AtR.rows() != n || AtR.cols() != P0.cols() ||
      K.rows() != n || K.cols() != n ||
      (P_ref && (P_ref->rows() != n || P_ref->cols() != P0.cols())))
    throw Error("solveThinPlateNormalEquations: inconsistent sizes for " + std::to_string(n) +
                " control points");
  const Eigen::MatrixXd M = AtA + alpha * K + beta * Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd rhs = AtR;
  if (P_ref) rhs -= alpha * K * (P0 - *P_ref);
  // CHOSEN: up to 128 control points (the orbit's surfaces, 72–96) a Cholesky factorisation:
  // M is symmetric positive definite for β > 0, so it gives the SVD's solution to rounding, and
  // the JacobiSVD it replaces was a fifth of a phantom orbit's reconstruction (callgrind); the
  // SVD remains the fallback if the factorisation fails. The divide-and-conquer BDCSVD above
  // (the eyeball's hundreds of control points, β down to 1e-9).
  if (n <= 128) {
    const Eigen::LLT<Eigen::MatrixXd> llt(M);
    if (llt.info() == Eigen::Success) return llt.solve(rhs);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeThinU | Eigen::ComputeThinV);
    svd.setThreshold(1e-12);
    return svd.solve(rhs);
  }
  Eigen::BDCSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeThinU | Eigen::ComputeThinV);
  svd.setThreshold(1e-12);
  return svd.solve(rhs);
}

}  // namespace strabo::recon
