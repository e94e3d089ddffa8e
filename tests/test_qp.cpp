// The two QP solvers of control/qp.hpp on the same problems. Oracles: closed forms (a
// separable box-constrained QP; an equality-constrained QP through its KKT system) and, for
// a randomised suite and the problems the controllers pose, each solver against the other
// (Ipopt at tol 1e-12 against the exact active set): 1e-8 in the max norm for the random
// suite and the static fixation QPs; for the controller's per-step QPs, whose flat directions
// Ipopt resolves only to ~1e-2, the objectives to 1e-8 (control/qp.hpp).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "control/dynamic.hpp"
#include "control/fixation.hpp"
#include "control/qp.hpp"
#include "control/saccade.hpp"
#include "control/trajectory.hpp"
#include "core/error.hpp"
#include "model/urdf.hpp"
#include "optim/active_set_qp.hpp"
#include "optim/dense_kkt.hpp"
#include "optim/ipopt_app.hpp"
#include "plant/plant.hpp"
#include "strabo_test.hpp"

using namespace strabo;

namespace {

constexpr double kTol = 1e-8;

QpProblem boxProblem(const Eigen::VectorXd& q, const Eigen::VectorXd& c, double lo, double hi) {
  QpProblem p;
  const auto n = q.size();
  p.Q = q.asDiagonal();
  p.c = c;
  p.A.resize(0, n);
  p.b.resize(0);
  p.G.resize(0, n);
  p.g_lb.resize(0);
  p.lb = Eigen::VectorXd::Constant(n, lo);
  p.ub = Eigen::VectorXd::Constant(n, hi);
  return p;
}

/// A random strictly convex QP with n unknowns in [0, 1], m equalities and k inequalities,
/// feasible by construction (all constraints hold at a point inside the box) unless
/// `infeasible`, which adds two contradicting inequalities.
QpProblem randomProblem(std::mt19937& rng, int n, int m, int k, bool infeasible = false) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  auto rnd = [&](Eigen::Index r, Eigen::Index c) {
    Eigen::MatrixXd M(r, c);
    for (Eigen::Index i = 0; i < r; ++i)
      for (Eigen::Index j = 0; j < c; ++j) M(i, j) = U(rng);
    return M;
  };
  QpProblem p;
  const Eigen::MatrixXd B = rnd(n, n);
  // Condition numbers like the per-step QP's (effort weight against a rank-3 tracking term).
  const Eigen::MatrixXd H = rnd(3, n);
  p.Q = 1e-3 * Eigen::MatrixXd::Identity(n, n) + 0.05 * B * B.transpose() + H.transpose() * H;
  p.c = rnd(n, 1);
  p.lb = Eigen::VectorXd::Zero(n);
  p.ub = Eigen::VectorXd::Ones(n);
  Eigen::VectorXd xf(n);
  for (int i = 0; i < n; ++i) xf[i] = 0.5 + 0.45 * U(rng);
  p.A = rnd(m, n);
  p.b = p.A * xf;
  p.G = rnd(k + (infeasible ? 2 : 0), n);
  p.g_lb = p.G * xf;
  for (int j = 0; j < k; ++j) p.g_lb[j] -= 0.2 * (U(rng) + 1.0);  // some active, some not
  if (infeasible) {
    p.G.row(k + 1) = -p.G.row(k);
    p.g_lb[k] = p.G.row(k).dot(xf) + 0.5;
    p.g_lb[k + 1] = -p.g_lb[k] + 0.5;  // G_k x >= s + 0.5 and G_k x <= s
  }
  return p;
}

}  // namespace

TEST(ActiveSetQp, SeparableBoxQpIsTheClippedUnconstrainedMinimum) {
  // Closed form: with diagonal Q, x_i = clamp(-c_i/q_i, lo, hi).
  Eigen::VectorXd q(5), c(5);
  q << 1, 2, 3, 4, 5;
  c << -0.5, -4, 1, -2, 0.3;
  const QpProblem p = boxProblem(q, c, 0.0, 1.0);
  QpSolver s(QpMethod::ActiveSet);
  const QpResult r = s.solve(p);
  ASSERT_TRUE(r.converged) << r.status;
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r.x[i], std::clamp(-c[i] / q[i], 0.0, 1.0), 1e-15);
}

TEST(ActiveSetQp, EqualityConstrainedQpMatchesItsKktSystem) {
  // Closed form: without active bounds, [Q Aᵀ; A 0][x; -λ] = [-c; b].
  std::mt19937 rng(7);
  QpProblem p = randomProblem(rng, 6, 2, 0);
  p.lb.setConstant(-1e3);
  p.ub.setConstant(1e3);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(8, 8);
  K.topLeftCorner(6, 6) = p.Q;
  K.topRightCorner(6, 2) = p.A.transpose();
  K.bottomLeftCorner(2, 6) = p.A;
  Eigen::VectorXd rhs(8);
  rhs << -p.c, p.b;
  const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
  QpSolver s(QpMethod::ActiveSet);
  const QpResult r = s.solve(p);
  ASSERT_TRUE(r.converged) << r.status;
  EXPECT_LT((r.x - sol.head(6)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(r.constraint_violation, 1e-12);
}

TEST(ActiveSetQp, RandomisedSuiteAgreesWithIpopt) {
  // 400 random problems, 3-12 unknowns, 0-3 equalities, 0-6 inequalities, and 40 infeasible
  // ones: the same solution to 1e-8 (max norm), or both report infeasibility.
  std::mt19937 rng(20231);
  std::uniform_int_distribution<int> N(3, 12), M(0, 3), K(0, 6);
  QpSolver ipopt(QpMethod::Ipopt), active(QpMethod::ActiveSet);
  double worst = 0, worst_max = 0;
  for (int trial = 0; trial < 440; ++trial) {
    const int n = N(rng);
    const int m = std::min(M(rng), n - 1);
    const bool infeasible = trial >= 400;
    const QpProblem p = randomProblem(rng, n, m, K(rng), infeasible);
    const QpResult a = active.solve(p);
    const QpResult b = ipopt.solve(p);
    if (infeasible) {
      EXPECT_FALSE(a.converged) << "trial " << trial;
      EXPECT_FALSE(b.converged) << "trial " << trial;
      continue;
    }
    ASSERT_TRUE(a.converged) << "trial " << trial << ": " << a.status;
    ASSERT_TRUE(b.converged) << "trial " << trial << ": " << b.status;
    const double d = (a.x - b.x).cwiseAbs().maxCoeff();
    worst_max = std::max(worst_max, d);
    worst = std::max(worst, qpDistance(p, a.x, b.x));
    EXPECT_LT(d, kTol) << "trial " << trial << " n=" << n << " m=" << m;
    EXPECT_LT(a.constraint_violation, 1e-12) << "trial " << trial;
    EXPECT_GE(a.x.minCoeff(), -1e-14);
    EXPECT_LE(a.x.maxCoeff(), 1.0 + 1e-14);
  }
  RecordProperty("max_q_norm_difference", std::to_string(worst));
  RecordProperty("max_abs_difference", std::to_string(worst_max));
  std::printf("randomised suite: largest difference %.3g (Q-norm), %.3g (max norm)\n", worst,
              worst_max);
}

TEST(ActiveSetQp, WarmStartedSequenceMatchesTheActiveSetWithEitherPush) {
  // A sequence of problems each a small change of the last (as the controller's successive
  // steps: the linear term and the inequalities' bounds drift), Ipopt warm-started from the
  // previous solution with Ipopt's warm-start pushes (1e-3) and with the per-step controller's
  // (perStepQpOptions, 1e-10): every solution the active set's to 1e-8 (max norm). The small
  // pushes must also reach Ipopt: fewer iterations over the sequence than the stock ones (the
  // counts are deterministic).
  std::mt19937 rng(515);
  std::normal_distribution<double> dN(0.0, 1.0);
  QpSolverOptions stock = perStepQpOptions();
  stock.warm_start_push = 0;
  const QpSolverOptions small = perStepQpOptions();
  ASSERT_EQ(small.warm_start_push, 1e-10);
  for (const int n : {6, 10}) {
    const QpProblem base = randomProblem(rng, n, 0, 4);
    QpSolver ipopt_stock(stock), ipopt_small(small), active(QpMethod::ActiveSet);
    int it_stock = 0, it_small = 0;
    double worst = 0;
    QpProblem p = base;
    for (int step = 0; step < 60; ++step) {
      for (Eigen::Index i = 0; i < p.c.size(); ++i) p.c[i] += 0.02 * dN(rng);
      for (Eigen::Index j = 0; j < p.g_lb.size(); ++j) p.g_lb[j] += 0.005 * dN(rng);
      const QpResult a = active.solve(p);
      ASSERT_TRUE(a.converged) << "n=" << n << " step " << step << ": " << a.status;
      const QpResult b = ipopt_stock.solve(p);  // from its own last solution
      const QpResult c = ipopt_small.solve(p);
      ASSERT_TRUE(b.converged) << "n=" << n << " step " << step << ": " << b.status;
      ASSERT_TRUE(c.converged) << "n=" << n << " step " << step << ": " << c.status;
      it_stock += b.iterations;
      it_small += c.iterations;
      const double d =
          std::max((a.x - b.x).cwiseAbs().maxCoeff(), (a.x - c.x).cwiseAbs().maxCoeff());
      worst = std::max(worst, d);
      EXPECT_LT(d, kTol) << "n=" << n << " step " << step;
    }
    std::printf(
        "warm-started sequence n=%d: Ipopt iterations %d (pushes 1e-3), %d (1e-10); "
        "largest difference from the active set %.3g\n",
        n, it_stock, it_small, worst);
    EXPECT_LT(it_small, it_stock) << "n=" << n;
  }
}

TEST(ActiveSetQp, RejectsABadWarmStartPush) {
  QpSolverOptions o = perStepQpOptions();
  for (const double bad : {-1e-10, 1.0, std::nan("")}) {
    o.warm_start_push = bad;
    EXPECT_THROW(QpSolver s(o), Error) << bad;
  }
}

TEST(DenseKkt, InertiaAndSolutionOfRandomIndefiniteMatrices) {
  // Oracle: matrices built as V·diag(d)·Vᵀ with V orthogonal and d of known signs (Sylvester's
  // law of inertia: exactly the negative entries of d are negative eigenvalues), entered as
  // 1-based triplets from both triangles with some entries split into summed duplicates, as
  // Ipopt hands them over. The solution's residual must be at rounding level.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::uniform_int_distribution<int> Ndist(1, 24);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = Ndist(rng);
    Eigen::MatrixXd R(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) R(i, j) = U(rng);
    const Eigen::MatrixXd V = Eigen::HouseholderQR<Eigen::MatrixXd>(R).householderQ();
    Eigen::VectorXd d(n);
    int negative = 0;
    for (int i = 0; i < n; ++i) {
      const double mag = std::pow(10.0, 6.0 * (U(rng) + 1.0) / 2.0 - 3.0);  // 1e-3 .. 1e3
      d[i] = U(rng) < 0 ? -mag : mag;
      if (d[i] < 0) ++negative;
    }
    const Eigen::MatrixXd M = V * d.asDiagonal() * V.transpose();
    std::vector<int> irn, jcn;
    std::vector<double> val;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j <= i; ++j) {
        const bool upper = (i + j) % 2 == 1;  // either triangle
        const int r = upper ? j : i, c = upper ? i : j;
        if ((i * 7 + j) % 5 == 0) {  // a duplicate pair summing to the entry
          irn.push_back(r + 1);
          jcn.push_back(c + 1);
          val.push_back(0.25 * M(i, j));
          irn.push_back(c + 1);
          jcn.push_back(r + 1);
          val.push_back(0.75 * M(i, j));
        } else {
          irn.push_back(r + 1);
          jcn.push_back(c + 1);
          val.push_back(M(i, j));
        }
      }
    Eigen::VectorXd rhs(n);
    for (int i = 0; i < n; ++i) rhs[i] = U(rng);
    Eigen::VectorXd x = rhs;
    int neg = -1;
    ASSERT_TRUE(optim::denseKktSolve(n, static_cast<int>(val.size()), irn.data(), jcn.data(),
                                     val.data(), x.data(), neg))
        << "trial " << trial;
    EXPECT_EQ(neg, negative) << "trial " << trial << " n=" << n;
    const double cond = d.cwiseAbs().maxCoeff() / d.cwiseAbs().minCoeff();
    EXPECT_LT((M * x - rhs).norm(), 1e-13 * cond * (1.0 + rhs.norm())) << "trial " << trial;
  }
}

TEST(DenseKkt, ReportsASingularMatrix) {
  // [1 0; 0 0]: an exactly zero pivot; and an index out of range.
  const int irn[] = {1, 2}, jcn[] = {1, 2};
  const double v[] = {1.0, 0.0};
  double rhs[] = {1.0, 1.0};
  int neg = 0;
  EXPECT_FALSE(optim::denseKktSolve(2, 2, irn, jcn, v, rhs, neg));
  const int bad[] = {1, 3};
  const double w[] = {1.0, 1.0};
  EXPECT_FALSE(optim::denseKktSolve(2, 2, bad, jcn, w, rhs, neg));
}

TEST(DenseKkt, IpoptWithTheDenseSolverMatchesIpoptWithMumps) {
  // The same Ipopt algorithm and options with its KKT systems solved by MUMPS or by the dense
  // LDLᵀ: the iterates differ by rounding only, so the solutions agree far inside the QP
  // tolerance (1e-8), on the random suite's problems (3-12 unknowns, equalities and
  // inequalities).
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> N(3, 12), M(0, 3), K(0, 6);
  QpSolverOptions mumps_opt, dense_opt;
  mumps_opt.dense_kkt = false;
  dense_opt.dense_kkt = true;
  QpSolver mumps(mumps_opt), dense(dense_opt);
  double worst = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const int n = N(rng);
    const QpProblem p = randomProblem(rng, n, std::min(M(rng), n - 1), K(rng));
    const QpResult a = mumps.solve(p), b = dense.solve(p);
    ASSERT_TRUE(a.converged && b.converged) << "trial " << trial;
    EXPECT_EQ(a.iterations, b.iterations) << "trial " << trial;
    worst = std::max(worst, (a.x - b.x).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-10);
  std::printf("dense vs MUMPS KKT: largest difference %.3g (max norm)\n", worst);
}

TEST(IpoptTimers, IpoptReadsStraboClocksNotGetrusage) {
  // strabo's definitions of Ipopt's clock functions take the place of libipopt's (symbol
  // interposition, optim/ipopt_app.cpp): an Ipopt solve must call them, about twice per timed
  // task. If libipopt were linked so that it bound its own clocks (e.g. -Bsymbolic), the count
  // would stay put and Ipopt would be back to two getrusage system calls per clock reading.
  std::mt19937 rng(3);
  const QpProblem p = randomProblem(rng, 6, 1, 2);
  QpSolver ipopt(QpMethod::Ipopt);
  const long before = optim::ipoptClockCalls();
  const QpResult r = ipopt.solve(p);
  ASSERT_TRUE(r.converged);
  EXPECT_GT(optim::ipoptClockCalls() - before, 10L * r.iterations);
}

TEST(ActiveSetQp, RejectsAnIndefiniteHessianAndBadDimensions) {
  Eigen::VectorXd q(2), c(2);
  q << 1, -1;
  c << 0, 0;
  QpSolver s(QpMethod::ActiveSet);
  EXPECT_THROW(s.solve(boxProblem(q, c, 0, 1)), Error);
  QpProblem p = boxProblem(Eigen::Vector2d(1, 1), c, 0, 1);
  p.c.resize(3);
  EXPECT_THROW(s.solve(p), Error);
  EXPECT_THROW(parseQpMethod("simplex"), Error);
  EXPECT_EQ(parseQpMethod("active-set"), QpMethod::ActiveSet);
}

namespace {
const Model& modelFile(const std::string& name) {
  static std::map<std::string, Model> cache;
  auto it = cache.find(name);
  if (it == cache.end())
    it = cache.emplace(name, readModel(test::sourcePath("models/" + name))).first;
  return it->second;
}
}  // namespace

TEST(ActiveSetQp, FixationGridMatchesIpoptOnEveryModel) {
  // The static fixation QPs (equality torque balance, tonic floors, layer constraints) of a
  // 3×3 grid at 20°, every model file: the same innervation from either solver.
  for (const char* name : {"normal_idealized.urdf", "normal_physiological.urdf"}) {
    const Plant plant(modelFile(name));
    for (double h : {-20.0, 0.0, 20.0})
      for (double v : {-20.0, 0.0, 20.0}) {
        FixationTarget t;
        t.horizontal_deg = h;
        t.vertical_deg = v;
        FixationOptions oi, oa;
        oa.qp.method = QpMethod::ActiveSet;
        const FixationResult ri = solveFixation(plant.mechanics(), t, oi);
        const FixationResult ra = solveFixation(plant.mechanics(), t, oa);
        ASSERT_EQ(ri.strand_innervation.size(), ra.strand_innervation.size());
        for (std::size_t k = 0; k < ri.strand_innervation.size(); ++k)
          EXPECT_NEAR(ri.strand_innervation[k], ra.strand_innervation[k], kTol)
              << name << " gaze " << h << "," << v << " strand " << k;
      }
  }
}

TEST(ActiveSetQp, EveryPerStepQpOfASaccadeMatchesIpopt) {
  // The controller's own QPs: with STRABO_QP_CROSSCHECK every solve runs both solvers and
  // throws if their objectives differ by more than 1e-8 (relative to 1 + |f|). The points
  // themselves differ along the QPs' flat directions by up to ~1e-2 (Ipopt's KKT tolerance;
  // Q-norm < 2e-6), where the active set is exact. A 10° saccade, both pulley models.
  ASSERT_EQ(setenv("STRABO_QP_CROSSCHECK", "1e-8", 1), 0);
  for (const char* name : {"normal_idealized.urdf", "normal_physiological.urdf"}) {
    const Plant plant(modelFile(name));
    SaccadeOptions opt;
    opt.settle_s = 0.05;
    SaccadeRun run;
    EXPECT_NO_THROW(run = runSaccade(plant, 0, 0, 10, 0, opt)) << name;
    EXPECT_GT(run.controller.solves, 50) << name;
    EXPECT_EQ(run.controller.failures, 0) << name;
  }
  unsetenv("STRABO_QP_CROSSCHECK");
}
