// A dense symmetric indefinite linear solver for Ipopt's KKT systems of small problems.
//
// Ipopt solves one augmented (KKT) system per iteration with a sparse direct solver. For the
// per-step innervation QPs (6–18 unknowns, bounds and a few inequalities) the sparse machinery
// costs far more than the arithmetic: MUMPS 5.5, the only sparse solver in Debian's Ipopt,
// recomputes its save/restore memory accounting (dmumps_compute_memory_save, Fortran string
// selects over every field of its instance) at the end of each of its calls — about 53 % of a
// default saccade's instructions, with no option to turn it off.
//
// This module plugs a dense Bunch–Kaufman LDLᵀ (LAPACK dsytf2/dsytrs: Bunch & Kaufman 1977,
// Math. Comp. 31:163-179) into Ipopt through the linear-solver loader's entry points for MA27
// (LSL_setMA27: Ipopt's Ma27TSolverInterface then calls these functions in place of HSL's
// MA27, which is not used or needed): the same triplet input, the same inertia (the number of
// negative eigenvalues, from the 1×1 and 2×2 pivots of D) that Ipopt's inertia correction
// needs, and exact-zero pivots reported as singular as MA27 does. The factor is kept in the
// workspace Ipopt hands over (A holds L and D column-major, IW the pivot sequence). No state
// outside those arrays: safe with several Ipopt applications and threads.
//
// Ipopt-internal: include from .cpp files that configure an IpoptApplication.
#pragma once
#include <IpOptionsList.hpp>

namespace strabo::optim {

/// Selects the dense solver for one application's options (linear_solver "ma27", routed to
/// the dense LDLᵀ; no linear-system scaling). Registers the entry points once per process.
void useDenseKktSolver(Ipopt::OptionsList& options);

/// The dense solver on a symmetric matrix given as 1-based triplets (either triangle, duplicates
/// summed), for the tests: solves A x = rhs in place; returns false if A is singular.
/// `negative_eigenvalues` receives the inertia's negative count.
bool denseKktSolve(int n, int nz, const int* irn, const int* jcn, const double* values, double* rhs,
                   int& negative_eigenvalues);

}  // namespace strabo::optim
