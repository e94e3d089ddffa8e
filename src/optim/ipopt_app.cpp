#include "optim/ipopt_app.hpp"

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
