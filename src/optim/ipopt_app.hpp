// The one Ipopt set-up shared by every optimisation in strabo (the per-step innervation QPs,
// the strain registration QP, the strand packing of the reconstruction): MUMPS (the only
// linear solver in Debian's Ipopt), silent, and the few options each problem class sets.
// Includes Ipopt's headers: include it from .cpp files only.
#pragma once
#include <IpIpoptApplication.hpp>
#include <string>

namespace strabo::optim {

struct IpoptSettings {
  double tol = 1e-10;
  int max_iter = 500;
  /// Constant Hessian and constraint Jacobians (quadratic programs): Ipopt evaluates them once.
  bool constant_derivatives = false;
  double constr_viol_tol = 0;  ///< 0: Ipopt's default (1e-4)
  bool adaptive_mu = false;    ///< mu_strategy adaptive (non-convex problems)
  bool mehrotra = false;       ///< Mehrotra's predictor-corrector (convex QPs)
  /// The dense LDLᵀ (optim/dense_kkt.hpp) for the KKT systems instead of MUMPS: small dense
  /// problems, where MUMPS's per-call overhead is most of the solve.
  bool dense_kkt = false;
};

/// A silent, initialised application. @throws Error naming `who` if Ipopt cannot start.
Ipopt::SmartPtr<Ipopt::IpoptApplication> makeIpoptApplication(const IpoptSettings& settings,
                                                              const std::string& who);

bool ipoptSucceeded(Ipopt::ApplicationReturnStatus status);
/// Ipopt's return status in words ("solved", "infeasible", ...).
const char* ipoptStatusText(Ipopt::ApplicationReturnStatus status);

/// How often Ipopt has read its CPU clock in this process. strabo defines Ipopt's clock
/// functions (CpuTime, SysTime, WallclockTime) itself, without system calls (ipopt_app.cpp):
/// this count grows with every Ipopt iteration only while libipopt really calls them.
long ipoptClockCalls();

}  // namespace strabo::optim
