#include "control/qp.hpp"

#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <sstream>

#include "core/error.hpp"
#include "core/number.hpp"
#include "optim/ipopt_app.hpp"

namespace strabo {

namespace {

using Ipopt::Index;
using Ipopt::Number;

/// The QP as an Ipopt TNLP. One object lives as long as the solver: the problem's data are
/// copied into it (same sizes: no allocation) and Ipopt re-optimises it with its structure
/// (sparsity, the MUMPS symbolic analysis) kept. The last solution's multipliers warm-start
/// the next solve.
class QpNlp : public Ipopt::TNLP {
 public:
  void set(const QpProblem& p, const Eigen::VectorXd& x0) {
    p_ = p;
    const auto me = p.A.rows(), mi = p.G.rows();
    C_.resize(me + mi, p.Q.rows());
    if (me) C_.topRows(me) = p.A;
    if (mi) C_.bottomRows(mi) = p.G;
    x0_ = x0;
  }
  bool sameShape(const QpProblem& p) const {
    return p_.Q.rows() == p.Q.rows() && C_.rows() == p.A.rows() + p.G.rows() &&
           p_.A.rows() == p.A.rows();
  }
  bool hasMultipliers() const { return has_multipliers_; }
  void forgetMultipliers() { has_multipliers_ = false; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = static_cast<Index>(p_.Q.rows());
    m = static_cast<Index>(C_.rows());
    nnz_jac = n * m;
    nnz_h = n * (n + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (Index i = 0; i < n; ++i) {
      xl[i] = p_.lb[i];
      xu[i] = p_.ub[i];
    }
    const Index me = static_cast<Index>(p_.A.rows());
    for (Index j = 0; j < me; ++j) {
      gl[j] = p_.b[j];
      gu[j] = p_.b[j];
    }
    for (Index j = me; j < m; ++j) {
      gl[j] = p_.g_lb[j - me];
      gu[j] = 2e19;
    }  // Ipopt's +inf
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool init_z, Number* z_L, Number* z_U, Index m,
                          bool init_lambda, Number* lambda) override {
    for (Index i = 0; i < n; ++i) x[i] = x0_[i];
    if (init_z) {
      for (Index i = 0; i < n; ++i) {
        z_L[i] = zl_[i];
        z_U[i] = zu_[i];
      }
    }
    if (init_lambda) {
      for (Index j = 0; j < m; ++j) lambda[j] = lambda_[j];
    }
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    Eigen::Map<const Eigen::VectorXd> X(x, n);
    f = 0.5 * X.dot(p_.Q * X) + p_.c.dot(X);
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    Eigen::Map<const Eigen::VectorXd> X(x, n);
    Eigen::Map<Eigen::VectorXd>(g, n).noalias() = p_.Q * X + p_.c;
    return true;
  }
  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    Eigen::Map<const Eigen::VectorXd> X(x, n);
    if (m > 0) Eigen::Map<Eigen::VectorXd>(g, m).noalias() = C_ * X;
    return true;
  }
  bool eval_jac_g(Index n, const Number*, bool, Index m, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    Index k = 0;
    for (Index j = 0; j < m; ++j)
      for (Index i = 0; i < n; ++i) {
        if (values)
          values[k] = C_(j, i);
        else {
          iRow[k] = j;
          jCol[k] = i;
        }
        ++k;
      }
    return true;
  }
  bool eval_h(Index n, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index,
              Index* iRow, Index* jCol, Number* values) override {
    Index k = 0;
    for (Index r = 0; r < n; ++r)
      for (Index c = 0; c <= r; ++c) {
        if (values)
          values[k] = obj_factor * p_.Q(r, c);
        else {
          iRow[k] = r;
          jCol[k] = c;
        }
        ++k;
      }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number*, const Number* lambda,
                         Number obj, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    obj_ = obj;
    has_multipliers_ = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
    if (has_multipliers_) {
      zl_ = Eigen::Map<const Eigen::VectorXd>(z_L, n);
      zu_ = Eigen::Map<const Eigen::VectorXd>(z_U, n);
      lambda_ = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    }
  }

  Eigen::VectorXd x_;
  double obj_ = 0;

 private:
  QpProblem p_;
  Eigen::MatrixXd C_;  // [A; G]
  Eigen::VectorXd x0_, zl_, zu_, lambda_;
  bool has_multipliers_ = false;
};

double violation(const QpProblem& p, const Eigen::VectorXd& x) {
  double v = p.A.rows() ? (p.A * x - p.b).cwiseAbs().maxCoeff() : 0.0;
  if (p.G.rows()) v = std::max(v, (p.g_lb - p.G * x).cwiseMax(0.0).maxCoeff());
  return v;
}

}  // namespace

double qpDistance(const QpProblem& p, const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  const Eigen::VectorXd d = x - y;
  return std::sqrt(std::max(0.0, d.dot(p.Q * d)));
}

double qpCrossCheckTolerance() {
  const char* s = std::getenv("STRABO_QP_CROSSCHECK");
  if (!s || !*s) return 0;
  double v = 0;
  if (!parseFiniteNumber(s, v) || !(v > 0))
    throw Error("STRABO_QP_CROSSCHECK must be a positive tolerance, got '" + std::string(s) + "'");
  return v;
}

QpMethod parseQpMethod(const std::string& name) {
  if (name == "ipopt") return QpMethod::Ipopt;
  if (name == "active-set") return QpMethod::ActiveSet;
  throw Error("unknown QP solver '" + name + "' (ipopt or active-set)");
}

const char* qpMethodName(QpMethod m) { return m == QpMethod::Ipopt ? "ipopt" : "active-set"; }

struct QpSolver::Impl {
  QpSolverOptions opt;
  QpMethod method;
  double crosscheck = 0;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<QpNlp> nlp;
  bool solved_once = false;  // OptimizeTNLP has run on nlp (ReOptimizeTNLP is allowed)
  bool warm_option = false;  // warm_start_init_point currently "yes"
  Eigen::VectorXd last;

  QpResult ipopt(const QpProblem& p, const Eigen::VectorXd* warm);
  QpResult activeSet(const QpProblem& p) const;
};

QpResult QpSolver::Impl::ipopt(const QpProblem& p, const Eigen::VectorXd* warm) {
  const auto n = p.Q.rows();
  if (!Ipopt::IsValid(app)) {
    optim::IpoptSettings s;
    // tol 1e-12 when tuned: the per-step QPs are flat (see qpDistance in qp.hpp) and a KKT
    // residual of 1e-10 leaves up to ~1e-6 in their Q-norm from a warm start.
    s.tol = opt.tuned_options ? 1e-12 : 1e-10;
    s.max_iter = 200;
    s.constant_derivatives = true;
    s.mehrotra = true;
    s.dense_kkt = opt.dense_kkt;
    app = optim::makeIpoptApplication(s, "QP");
    if (opt.tuned_options) {
      const Ipopt::SmartPtr<Ipopt::OptionsList> o = app->Options();  // held: the app owns it
      // A 6-12 variable dense QP: its KKT systems go to the dense LDLᵀ (dense_kkt; MUMPS's
      // per-call overhead was over half of a default saccade). With MUMPS, its default workspace
      // (mumps_mem_percent 1000, ten times its estimate) is allocated and page-faulted on every
      // factorisation, so it is cut to 5 %. The gradient-based
      // scaling is unnecessary for a problem the callers already normalise; one solve per
      // step (no residual checks and iterative refinement) is enough for a convex QP.
      if (!opt.dense_kkt) o->SetIntegerValue("mumps_mem_percent", 5);
      o->SetStringValue("nlp_scaling_method", "none");
      o->SetStringValue("fast_step_computation", "yes");
      // The bounds as stated (Ipopt relaxes them by 1e-8 by default: a solution then lies up
      // to 1e-8 outside them).
      o->SetNumericValue("bound_relax_factor", 0.0);
      // No early "acceptable" termination (Ipopt's default accepts 1e-6 after 15 iterations).
      o->SetNumericValue("acceptable_tol", 1e-11);
    }
    if (opt.warm_start_push > 0) {  // see QpSolverOptions::warm_start_push
      const Ipopt::SmartPtr<Ipopt::OptionsList> o = app->Options();
      o->SetNumericValue("warm_start_bound_push", opt.warm_start_push);
      o->SetNumericValue("warm_start_slack_bound_push", opt.warm_start_push);
      o->SetNumericValue("warm_start_mult_bound_push", opt.warm_start_push);
    }
    nlp = new QpNlp();
  }
  Eigen::VectorXd x0;
  if (warm && warm->size() == n)
    x0 = *warm;
  else if (last.size() == n)
    x0 = last;
  else
    x0 = 0.5 * (p.lb + p.ub);
  x0 = x0.cwiseMax(p.lb).cwiseMin(p.ub);
  if (!opt.reuse_problem) nlp = new QpNlp();  // a fresh problem object: Ipopt re-initialises
  const bool same = opt.reuse_problem && solved_once && nlp->sameShape(p);
  if (!same) nlp->forgetMultipliers();
  nlp->set(p, x0);
  // Warm start from the last solution's multipliers (the primal point comes from x0 anyway):
  // the barrier starts near the previous active set instead of the centre of the box.
  const bool warm_now = opt.warm_start && nlp->hasMultipliers();
  if (warm_now != warm_option) {
    const Ipopt::SmartPtr<Ipopt::OptionsList> o = app->Options();
    o->SetStringValue("warm_start_init_point", warm_now ? "yes" : "no");
    warm_option = warm_now;
  }
  const Ipopt::SmartPtr<Ipopt::TNLP> tnlp(Ipopt::GetRawPtr(nlp));
  const Ipopt::ApplicationReturnStatus st =
      same ? app->ReOptimizeTNLP(tnlp) : app->OptimizeTNLP(tnlp);
  solved_once = true;
  QpResult r;
  r.status = optim::ipoptStatusText(st);
  r.converged = optim::ipoptSucceeded(st);
  if (nlp->x_.size() == n) {
    r.x = nlp->x_;
    r.objective = nlp->obj_;
    r.constraint_violation = violation(p, r.x);
    if (Ipopt::IsValid(app->Statistics())) r.iterations = app->Statistics()->IterationCount();
    if (r.converged) last = r.x;
  }
  return r;
}

QpResult QpSolver::Impl::activeSet(const QpProblem& p) const {
  const optim::ActiveSetResult a = optim::solveActiveSetQp(p);
  QpResult r;
  r.x = a.x;
  r.objective = a.objective;
  r.iterations = a.iterations;
  r.converged = a.solved;
  r.status = a.status;
  r.constraint_violation = violation(p, r.x);
  return r;
}

QpSolverOptions perStepQpOptions() {
  QpSolverOptions o;
  o.warm_start_push = 1e-10;
  return o;
}

QpSolver::QpSolver(QpMethod method) : QpSolver(QpSolverOptions{method}) {}

QpSolver::QpSolver(const QpSolverOptions& options) : impl_(std::make_unique<Impl>()) {
  if (!(options.warm_start_push >= 0 && options.warm_start_push < 1))
    throw Error("QP solver: warm_start_push must lie in [0, 1)");
  impl_->opt = options;
  impl_->method = options.method;
  impl_->crosscheck = qpCrossCheckTolerance();
}

QpSolver::~QpSolver() = default;

QpMethod QpSolver::method() const { return impl_->method; }

QpResult QpSolver::solve(const QpProblem& p, const Eigen::VectorXd* warm) {
  optim::checkDenseQp(p);
  auto& I = *impl_;
  QpResult r = I.method == QpMethod::Ipopt ? I.ipopt(p, warm) : I.activeSet(p);
  if (I.crosscheck > 0) {
    const QpResult o = I.method == QpMethod::Ipopt ? I.activeSet(p) : I.ipopt(p, warm);
    const QpResult& ip = I.method == QpMethod::Ipopt ? r : o;
    const QpResult& as = I.method == QpMethod::Ipopt ? o : r;
    std::ostringstream msg;
    msg.precision(3);
    if (ip.converged != as.converged) {
      msg << "QP cross-check: Ipopt " << ip.status << ", active set " << as.status;
      throw Error(msg.str());
    }
    if (ip.converged) {
      // The objectives: along a flat direction the points may differ by far more (reported).
      const double gap = std::abs(ip.objective - as.objective) / (1.0 + std::abs(as.objective));
      if (!(gap <= I.crosscheck)) {
        msg << "QP cross-check: Ipopt's and the active set's objectives differ by " << gap
            << " (relative; points: max norm " << (ip.x - as.x).cwiseAbs().maxCoeff() << ", Q-norm "
            << qpDistance(p, ip.x, as.x) << "; tolerance " << I.crosscheck << ", n = " << p.Q.rows()
            << "; objectives " << std::setprecision(15) << ip.objective << " (Ipopt, " << ip.status
            << ", " << ip.iterations << " iterations, violation " << ip.constraint_violation
            << ") and " << as.objective << ")";
        throw Error(msg.str());
      }
    }
  }
  return r;
}

}  // namespace strabo
