// Dense bounded quadratic programs:
//   minimise ½ xᵀQx + cᵀx  subject to  A x = b,  G x >= g_lb,  lb <= x <= ub.
// Used for static fixation (min Σa² with torque balance) and the per-step innervation QP.
// Two solvers for the same problem: Ipopt (interior point, MUMPS; the default) and an exact
// dual active-set method on Eigen (optim/active_set_qp.hpp), microseconds for these sizes.
#pragma once
#include <Eigen/Core>
#include <memory>
#include <string>

#include "optim/active_set_qp.hpp"

namespace strabo {

using QpProblem = optim::DenseQp;

enum class QpMethod { Ipopt, ActiveSet };

/// Distance of two points in the problem's own metric, sqrt((x−y)ᵀQ(x−y)). The per-step QPs
/// are flat (the effort weight against the rank-3 tracking term): Ipopt's KKT tolerance
/// (1e-12) leaves up to ~1e-2 in x there (max norm; < 2e-6 in this metric, the objectives
/// equal to 1e-11), where the active set is exact to rounding.
double qpDistance(const QpProblem& problem, const Eigen::VectorXd& x, const Eigen::VectorXd& y);

/// "ipopt" | "active-set". @throws Error naming the value otherwise.
QpMethod parseQpMethod(const std::string& name);
const char* qpMethodName(QpMethod method);

/// How a QpSolver solves. The Ipopt switches are all on by default; turning them off gives the
/// plain fresh solve of earlier versions (for measuring what each saves, bench/).
struct QpSolverOptions {
  QpMethod method = QpMethod::Ipopt;
  bool reuse_problem = true;  ///< one problem object, re-optimised while the dimensions stay
  bool warm_start = true;     ///< start from the last solution's multipliers
  bool tuned_options = true;  ///< Ipopt options for a small dense convex QP (see qp.cpp)
  /// Ipopt's KKT systems by a dense LDLᵀ instead of MUMPS (optim/dense_kkt.hpp).
  bool dense_kkt = true;
  /// How far a warm start's point, slacks and bound multipliers are pushed inside their bounds
  /// (Ipopt's warm_start_bound_push, warm_start_slack_bound_push, warm_start_mult_bound_push;
  /// relative to max(1, |x|)). 0 keeps Ipopt's 1e-3, which moves a start that lies on its
  /// active bounds back into the interior, so each re-solve re-converges its barrier there
  /// (9.4 iterations a QP on the physiological saccade). The per-step QPs use
  /// perStepQpOptions(); the static solves keep 0.
  double warm_start_push = 0;
};

/// The per-step controller's Ipopt settings: the defaults above with warm_start_push 1e-10.
/// CHOSEN: of the pushes measured on the 20° saccades (1e-3, 1e-6, 1e-9, 1e-10, 1e-12, 1e-14,
/// bench/README.md) the one with the fewest Ipopt iterations (1.1–1.6 a QP instead of 6–9)
/// whose trajectory is no further from the exact QP's (the active set's) than the 1e-3 pushes'
/// was, on both pulley models. Ipopt's answer along the QPs' flat directions moves with its
/// start whatever the pushes (see qpDistance).
QpSolverOptions perStepQpOptions();

struct QpResult {
  Eigen::VectorXd x;
  double objective = 0;
  double constraint_violation = 0;  ///< max |A x - b| and max(g_lb - G x, 0)
  int iterations = 0;
  bool converged = false;
  std::string status;  ///< the solver's status in words
};

/// The tolerance STRABO_QP_CROSSCHECK sets (see QpSolver), 0 when it is unset: with it on,
/// every QpSolver also runs Ipopt, which callers running solvers on several threads must not
/// do (Ipopt with MUMPS is not thread-safe). @throws Error if it is set but not a positive
/// number.
double qpCrossCheckTolerance();

/// Reusable solver. With Ipopt: one application (options set once), one problem object
/// re-optimised while the problem's dimensions stay the same, and a warm start (primal point
/// and multipliers) from the previous solution. The active-set method needs no start.
///
/// Verification hook: with the environment variable STRABO_QP_CROSSCHECK set to a tolerance
/// (e.g. 1e-8), every solve also runs the other method and throws Error if the two
/// objectives differ by more than it (relative to 1 + |f|) or only one of them solves.
class QpSolver {
 public:
  explicit QpSolver(QpMethod method = QpMethod::Ipopt);
  explicit QpSolver(const QpSolverOptions& options);
  ~QpSolver();
  QpSolver(const QpSolver&) = delete;
  QpSolver& operator=(const QpSolver&) = delete;

  /// Solves; never throws for infeasibility (check converged/status). @throws Error on bad
  /// dimensions or if Ipopt cannot be initialised.
  QpResult solve(const QpProblem& problem, const Eigen::VectorXd* warm_start = nullptr);
  QpMethod method() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace strabo
