#include "control/qp.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace strabo {

namespace {

using Ipopt::Index;
using Ipopt::Number;

class QpNlp : public Ipopt::TNLP {
 public:
  QpNlp(const QpProblem& p, const Eigen::VectorXd& x0) : p_(p), x0_(x0) {
    C_.resize(p.A.rows() + p.G.rows(), p.Q.rows());
    if (p.A.rows()) C_.topRows(p.A.rows()) = p.A;
    if (p.G.rows()) C_.bottomRows(p.G.rows()) = p.G;
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = static_cast<Index>(p_.Q.rows());
    m = static_cast<Index>(C_.rows());
    nnz_jac = n * m;
    nnz_h = n * (n + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (Index i = 0; i < n; ++i) { xl[i] = p_.lb[i]; xu[i] = p_.ub[i]; }
    const Index me = static_cast<Index>(p_.A.rows());
    for (Index j = 0; j < me; ++j) { gl[j] = p_.b[j]; gu[j] = p_.b[j]; }
    for (Index j = me; j < m; ++j) { gl[j] = p_.g_lb[j - me]; gu[j] = 2e19; }  // Ipopt's +inf
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool,
                          Number*) override {
    for (Index i = 0; i < n; ++i) x[i] = x0_[i];
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    Eigen::Map<const Eigen::VectorXd> X(x, n);
    f = 0.5 * X.dot(p_.Q * X) + p_.c.dot(X);
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    Eigen::Map<const Eigen::VectorXd> X(x, n);
    Eigen::Map<Eigen::VectorXd>(g, n) = p_.Q * X + p_.c;
    return true;
  }
  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    Eigen::Map<const Eigen::VectorXd> X(x, n);
    if (m > 0) Eigen::Map<Eigen::VectorXd>(g, m) = C_ * X;
    return true;
  }
  bool eval_jac_g(Index n, const Number*, bool, Index m, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    Index k = 0;
    for (Index j = 0; j < m; ++j)
      for (Index i = 0; i < n; ++i) {
        if (values) values[k] = C_(j, i);
        else { iRow[k] = j; jCol[k] = i; }
        ++k;
      }
    return true;
  }
  bool eval_h(Index n, const Number*, bool, Number obj_factor, Index, const Number*, bool,
              Index, Index* iRow, Index* jCol, Number* values) override {
    Index k = 0;
    for (Index r = 0; r < n; ++r)
      for (Index c = 0; c <= r; ++c) {
        if (values) values[k] = obj_factor * p_.Q(r, c);
        else { iRow[k] = r; jCol[k] = c; }
        ++k;
      }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number obj,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    obj_ = obj;
  }

  Eigen::VectorXd x_;
  double obj_ = 0;

 private:
  const QpProblem& p_;
  Eigen::VectorXd x0_;
  Eigen::MatrixXd C_;  // [A; G]
};

const char* statusText(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "solved";
    case Ipopt::Solved_To_Acceptable_Level: return "solved to acceptable level";
    case Ipopt::Infeasible_Problem_Detected: return "infeasible";
    case Ipopt::Maximum_Iterations_Exceeded: return "maximum iterations exceeded";
    case Ipopt::Restoration_Failed: return "restoration failed";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "search direction too small";
    default: return "failed";
  }
}

}  // namespace

struct QpSolver::Impl {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Eigen::VectorXd last;
};

QpSolver::QpSolver() : impl_(std::make_unique<Impl>()) {
  impl_->app = IpoptApplicationFactory();
  auto& o = *impl_->app->Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");
  o.SetStringValue("linear_solver", "mumps");  // the only one in Debian's Ipopt
  o.SetStringValue("hessian_constant", "yes");
  o.SetStringValue("jac_c_constant", "yes");
  o.SetStringValue("jac_d_constant", "yes");
  o.SetNumericValue("tol", 1e-10);
  o.SetIntegerValue("max_iter", 200);
  o.SetStringValue("mehrotra_algorithm", "yes");
  if (impl_->app->Initialize() != Ipopt::Solve_Succeeded)
    throw Error("Ipopt failed to initialise");
}

QpSolver::~QpSolver() = default;

QpResult QpSolver::solve(const QpProblem& p, const Eigen::VectorXd* warm) {
  const auto n = p.Q.rows();
  if (p.Q.cols() != n || p.c.size() != n || p.lb.size() != n || p.ub.size() != n ||
      (p.A.rows() > 0 && p.A.cols() != n) || p.b.size() != p.A.rows() ||
      (p.G.rows() > 0 && p.G.cols() != n) || p.g_lb.size() != p.G.rows())
    throw Error("internal: QP dimensions are inconsistent");
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(p.lb[i] <= p.ub[i])) throw Error("internal: QP bounds cross (lb > ub)");
  Eigen::VectorXd x0;
  if (warm && warm->size() == n) x0 = *warm;
  else if (impl_->last.size() == n) x0 = impl_->last;
  else x0 = 0.5 * (p.lb + p.ub);
  x0 = x0.cwiseMax(p.lb).cwiseMin(p.ub);
  Ipopt::SmartPtr<QpNlp> nlp = new QpNlp(p, x0);
  const Ipopt::ApplicationReturnStatus st = impl_->app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  QpResult r;
  r.status = statusText(st);
  r.converged = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
  if (nlp->x_.size() == n) {
    r.x = nlp->x_;
    r.objective = nlp->obj_;
    r.constraint_violation = p.A.rows() ? (p.A * r.x - p.b).cwiseAbs().maxCoeff() : 0.0;
    if (p.G.rows())
      r.constraint_violation = std::max(r.constraint_violation, (p.g_lb - p.G * r.x).cwiseMax(0.0).maxCoeff());
    if (Ipopt::IsValid(impl_->app->Statistics())) r.iterations = impl_->app->Statistics()->IterationCount();
    if (r.converged) impl_->last = r.x;
  }
  return r;
}

}  // namespace strabo
