// Dense bounded quadratic programs solved with Ipopt (MUMPS):
//   minimise ½ xᵀQx + cᵀx  subject to  A x = b,  G x >= g_lb,  lb <= x <= ub.
// Used for static fixation (min Σa² with torque balance) and the per-step innervation QP.
#pragma once
#include <Eigen/Core>
#include <memory>
#include <string>

namespace strabo {

struct QpProblem {
  Eigen::MatrixXd Q;   ///< n×n, symmetric positive semi-definite
  Eigen::VectorXd c;   ///< n
  Eigen::MatrixXd A;   ///< m×n equality constraints (m may be 0)
  Eigen::VectorXd b;   ///< m
  Eigen::VectorXd lb;  ///< n
  Eigen::VectorXd ub;  ///< n
  Eigen::MatrixXd G;   ///< k×n inequality constraints G x >= g_lb (k may be 0)
  Eigen::VectorXd g_lb;
};

struct QpResult {
  Eigen::VectorXd x;
  double objective = 0;
  double constraint_violation = 0;  ///< max |A x - b| and max(g_lb - G x, 0)
  int iterations = 0;
  bool converged = false;
  std::string status;  ///< Ipopt's status in words
};

/// Reusable solver: keeps one Ipopt application (options set once); warm-starts from the
/// previous solution when the problem size is unchanged.
class QpSolver {
 public:
  QpSolver();
  ~QpSolver();
  QpSolver(const QpSolver&) = delete;
  QpSolver& operator=(const QpSolver&) = delete;

  /// Solves; never throws for infeasibility (check converged/status). @throws Error on bad
  /// dimensions or if Ipopt cannot be initialised.
  QpResult solve(const QpProblem& problem, const Eigen::VectorXd* warm_start = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace strabo
