#include "optim/ipopt_app.hpp"

#include <IpUtils.hpp>
#include <atomic>
#include <ctime>

#include "core/error.hpp"
#include "optim/dense_kkt.hpp"

namespace strabo::optim {

Ipopt::SmartPtr<Ipopt::IpoptApplication> makeIpoptApplication(const IpoptSettings& s,
                                                              const std::string& who) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  const Ipopt::SmartPtr<Ipopt::OptionsList> o = app->Options();  // held: the app owns it
  o->SetIntegerValue("print_level", 0);
  o->SetStringValue("sb", "yes");
  if (s.dense_kkt)
    useDenseKktSolver(*o);
  else
    o->SetStringValue("linear_solver", "mumps");  // the only sparse one in Debian's Ipopt
  if (s.constant_derivatives) {
    o->SetStringValue("hessian_constant", "yes");
    o->SetStringValue("jac_c_constant", "yes");
    o->SetStringValue("jac_d_constant", "yes");
  }
  if (s.adaptive_mu) o->SetStringValue("mu_strategy", "adaptive");
  if (s.mehrotra) o->SetStringValue("mehrotra_algorithm", "yes");
  o->SetNumericValue("tol", s.tol);
  if (s.constr_viol_tol > 0) o->SetNumericValue("constr_viol_tol", s.constr_viol_tol);
  o->SetIntegerValue("max_iter", s.max_iter);
  if (app->Initialize() != Ipopt::Solve_Succeeded)
    throw Error(who + ": Ipopt failed to initialise");
  return app;
}

bool ipoptSucceeded(Ipopt::ApplicationReturnStatus s) {
  return s == Ipopt::Solve_Succeeded || s == Ipopt::Solved_To_Acceptable_Level;
}

const char* ipoptStatusText(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "solved";
    case Ipopt::Solved_To_Acceptable_Level:
      return "solved to acceptable level";
    case Ipopt::Infeasible_Problem_Detected:
      return "infeasible";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "maximum iterations exceeded";
    case Ipopt::Restoration_Failed:
      return "restoration failed";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "search direction too small";
    default:
      return "failed";
  }
}

}  // namespace strabo::optim

// Ipopt's clocks. Ipopt 3.11 times about twenty tasks of every iteration (TimedTask::Start and
// End in IpTimedTask.hpp), each reading CpuTime() and SysTime() through two getrusage system
// calls: 79 system calls per iteration of a 6-variable QP, 0.44 s of the 0.73 s a default 20°
// saccade took (CPU, this VM), with no option to switch the timing off. strabo never reads
// Ipopt's timing statistics and sets no max_cpu_time, so these definitions replace Ipopt's own
// (the executable's definition takes precedence over libipopt's: ELF symbol interposition,
// libipopt calls them through its procedure linkage table) with the monotonic clock, read in
// user space (vDSO) without a system call. CpuTime() therefore measures wall time; SysTime() 0.
// tests/test_qp.cpp (IpoptTimers) checks that Ipopt calls these.
namespace {
std::atomic<long> ipopt_clock_calls{0};
double monotonicSeconds() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
}  // namespace

long strabo::optim::ipoptClockCalls() { return ipopt_clock_calls.load(std::memory_order_relaxed); }

namespace Ipopt {
Number CpuTime() {
  ipopt_clock_calls.fetch_add(1, std::memory_order_relaxed);
  return monotonicSeconds();
}
Number SysTime() { return 0.0; }
Number WallclockTime() { return monotonicSeconds(); }
}  // namespace Ipopt
