#include "optim/dense_kkt.hpp"

#include <IpTypes.hpp>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <mutex>
#include <vector>

#include <HSLLoader.h>

// LAPACK (linked with Ipopt): the unblocked Bunch–Kaufman factorisation and its solve. The
// trailing argument is the hidden length of the CHARACTER argument (gfortran's convention).
extern "C" {
void dsytf2_(const char* uplo, const int* n, double* a, const int* lda, int* ipiv, int* info,
             std::size_t uplo_len);
void dsytrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda,
             const int* ipiv, double* b, const int* ldb, int* info, std::size_t uplo_len);
}

namespace strabo::optim {

namespace {

/// Assembles the lower triangle of the dense n×n matrix (column-major, leading dimension n)
/// from 1-based triplets, summing duplicates; false if an index is out of range.
bool assemble(int n, int nz, const int* irn, const int* jcn, const double* values, double* L) {
  std::fill(L, L + static_cast<std::ptrdiff_t>(n) * n, 0.0);
  for (int k = 0; k < nz; ++k) {
    int i = irn[k], j = jcn[k];
    if (i < 1 || i > n || j < 1 || j > n) return false;
    if (i < j) std::swap(i, j);
    L[static_cast<std::ptrdiff_t>(j - 1) * n + (i - 1)] += values[k];
  }
  return true;
}

/// Factorises in place (dsytf2 on the lower triangle). Returns the LAPACK info (> 0: an exactly
/// zero pivot, the matrix is singular) and the number of negative eigenvalues (Sylvester's law
/// of inertia: those of the block-diagonal D).
int factor(int n, double* L, int* ipiv, int& negative) {
  int info = 0;
  dsytf2_("L", &n, L, &n, ipiv, &info, 1);
  negative = 0;
  if (info != 0) return info;
  for (int k = 0; k < n;) {
    const double a = L[static_cast<std::ptrdiff_t>(k) * n + k];
    if (ipiv[k] > 0) {  // 1×1 pivot
      if (a < 0) ++negative;
      k += 1;
    } else {  // 2×2 pivot [a b; b c] in rows/columns k, k+1
      const double b = L[static_cast<std::ptrdiff_t>(k) * n + k + 1];
      const double c = L[static_cast<std::ptrdiff_t>(k + 1) * n + k + 1];
      const double det = a * c - b * b;
      if (det < 0)
        negative += 1;
      else if (a + c < 0)
        negative += 2;
      k += 2;
    }
  }
  return 0;
}

// The MA27 entry points, with the semantics Ipopt's Ma27TSolverInterface relies on (Ipopt
// 3.11): ID sets the controls; AD checks the structure and returns the workspace it needs
// (INFO(5) reals, INFO(6) integers); BD factorises A(1:NZ) into A (L and D, n×n) and IW (the
// pivots), INFO(15) = negative eigenvalues, IFLAG 3 = singular, -4 = LA too small (INFO(2)
// the size needed); CD solves one right-hand side in place.

void denseMa27id(ipfint* icntl, double* cntl) {
  std::fill(icntl, icntl + 30, 0);
  std::fill(cntl, cntl + 5, 0.0);
  cntl[0] = 0.1;  // pivot tolerance: unused (Bunch–Kaufman chooses its own pivots)
}

void denseMa27ad(ipfint* N, ipfint* NZ, const ipfint* irn, const ipfint* icn, ipfint*, ipfint*,
                 ipfint*, ipfint*, ipfint* nsteps, ipfint* iflag, ipfint*, double*, ipfint* info,
                 double* ops) {
  const int n = *N;
  std::fill(info, info + 20, 0);
  for (int k = 0; k < *NZ; ++k)
    if (irn[k] < 1 || irn[k] > n || icn[k] < 1 || icn[k] > n) {
      info[0] = 1;  // an index out of range (Ipopt reports it as an error in its matrices)
      info[1] = k + 1;
      break;
    }
  *iflag = info[0];
  *nsteps = 1;
  *ops = static_cast<double>(n) * n * n / 3.0;
  info[4] = std::max(1, n * n);  // reals: the dense factor
  info[5] = std::max(1, n);      // integers: the pivot sequence
}

void denseMa27bd(ipfint* N, ipfint* NZ, const ipfint* irn, const ipfint* icn, double* A, ipfint* LA,
                 ipfint* IW, ipfint* LIW, ipfint*, ipfint*, ipfint* maxfrt, ipfint*, ipfint*,
                 double*, ipfint* info) {
  const int n = *N;
  std::fill(info, info + 20, 0);
  *maxfrt = std::max(1, n);
  if (*LA < n * n || *LA < *NZ) {
    info[0] = -4;
    info[1] = std::max(n * n, *NZ);
    return;
  }
  if (*LIW < n) {
    info[0] = -3;
    info[1] = n;
    return;
  }
  // The values arrive in A(1:NZ); assemble into a scratch matrix, then factorise into A.
  thread_local std::vector<double> dense;
  dense.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
  if (!assemble(n, *NZ, irn, icn, A, dense.data())) {
    info[0] = -1;
    return;
  }
  if (!std::all_of(dense.begin(), dense.end(), [](double x) { return std::isfinite(x); })) {
    info[0] = -5;  // not factorisable; Ipopt treats it as singular
    return;
  }
  std::copy(dense.begin(), dense.end(), A);
  int negative = 0;
  const int z = factor(n, A, IW, negative);
  info[14] = negative;
  info[8] = n * n;
  info[9] = n;
  if (z > 0) {
    info[0] = 3;  // rank deficient (an exactly zero pivot, as MA27's default CNTL(3) = 0)
    info[1] = n - 1;
  }
}

void denseMa27cd(ipfint* N, double* A, ipfint*, ipfint* IW, ipfint*, double*, ipfint*, double* rhs,
                 ipfint*, ipfint*, ipfint*, double*) {
  const int n = *N, one = 1;
  int info = 0;
  dsytrs_("L", &n, &one, A, &n, IW, rhs, &n, &info, 1);
}

}  // namespace

void useDenseKktSolver(Ipopt::OptionsList& options) {
  static std::once_flag once;
  std::call_once(once, [] { LSL_setMA27(denseMa27ad, denseMa27bd, denseMa27cd, denseMa27id); });
  options.SetStringValue("linear_solver", "ma27");
  options.SetStringValue("linear_system_scaling", "none");  // MC19 (HSL) is not available
}

bool denseKktSolve(int n, int nz, const int* irn, const int* jcn, const double* values, double* rhs,
                   int& negative_eigenvalues) {
  std::vector<double> L(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
  std::vector<int> ipiv(static_cast<std::size_t>(n));
  if (!assemble(n, nz, irn, jcn, values, L.data())) return false;
  if (factor(n, L.data(), ipiv.data(), negative_eigenvalues) != 0) return false;
  const int one = 1;
  int info = 0;
  dsytrs_("L", &n, &one, L.data(), &n, ipiv.data(), rhs, &n, &info, 1);
  return info == 0;
}

}  // namespace strabo::optim
