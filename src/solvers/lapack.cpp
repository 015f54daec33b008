#include "solvers/lapack.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

#include <fmt/format.h>

extern "C" {
void openblas_set_num_threads(int);
// OpenBLAS's own (its fork handler's): stops the worker threads. Weak: a single-threaded OpenBLAS build
// has no workers and may not have the symbol.
int blas_thread_shutdown_(void) __attribute__((weak));
using lapack_select2 = int (*)(const double*, const double*);
using lapack_select3 = int (*)(const double*, const double*, const double*);
void dgees_(const char* jobvs, const char* sort, lapack_select2 select, const int* n, double* a, const int* lda,
            int* sdim, double* wr, double* wi, double* vs, const int* ldvs, double* work, const int* lwork, int* bwork,
            int* info, size_t, size_t);
void dgges_(const char* jobvsl, const char* jobvsr, const char* sort, lapack_select3 selctg, const int* n, double* a,
            const int* lda, double* b, const int* ldb, int* sdim, double* alphar, double* alphai, double* beta,
            double* vsl, const int* ldvsl, double* vsr, const int* ldvsr, double* work, const int* lwork, int* bwork,
            int* info, size_t, size_t, size_t);
void dgeev_(const char* jobvl, const char* jobvr, const int* n, double* a, const int* lda, double* wr, double* wi,
            double* vl, const int* ldvl, double* vr, const int* ldvr, double* work, const int* lwork, int* info, size_t,
            size_t);
void dtrsyl_(const char* trana, const char* tranb, const int* isgn, const int* m, const int* n, const double* a,
             const int* lda, const double* b, const int* ldb, double* c, const int* ldc, double* scale, int* info,
             size_t, size_t);
}

namespace flexarm::solvers {
namespace {
thread_local std::string lapack_error;  // XERBLA's last complaint on this thread (take_lapack_error)
}  // namespace
}  // namespace flexarm::solvers

// LAPACK's error handler, replacing OpenBLAS's (which prints to stdout) for the whole program: every
// LAPACK routine, ours, Ceres's or Ipopt's, calls XERBLA through the dynamic symbol the executable
// exports. The routine then returns INFO < 0 and its caller reports a failure with this message.
// `len`: Fortran's hidden length, declared int (gfortran passes size_t, OpenBLAS int; the low 32 bits
// are the length either way).
extern "C" void xerbla_(const char* name, const int* info, int len) {
  std::string routine(name, static_cast<size_t>(std::clamp(len, 0, 32)));
  while (!routine.empty() && routine.back() == ' ') routine.pop_back();
  flexarm::solvers::lapack_error =
      fmt::format("LAPACK {}: parameter {} had an illegal value (a NaN, an infinity or an overflow in its input)",
                  routine, info ? *info : 0);
}

namespace flexarm::solvers {

std::string take_lapack_error() {
  std::string e;
  e.swap(lapack_error);
  return e;
}

namespace {

/// OpenBLAS single-threaded unless the user says otherwise (OPENBLAS_NUM_THREADS / OMP_NUM_THREADS):
/// measured on the 2-core machine (bench_riccati), every CARE of n <= 200 solves 1.4-1.7x faster with
/// one BLAS thread (the decompositions make many small BLAS calls whose threads only spin and yield),
/// and the project's parallelism is over scenarios and jobs, not inside one factorisation.
/// The worker threads OpenBLAS starts when it is loaded spin in sched_yield for ~0.1 s before they
/// sleep: measured 0.13 s of CPU per process (`flexarm simulate` of the paper, 0.42 s of CPU instead of
/// 0.24 s), taken from the other core while `flexarm run` simulates two controllers and from every CLI
/// process of the test suite. Single-threaded, they are stopped at once (OpenBLAS restarts them itself
/// if a threaded call ever comes).
void single_threaded_blas() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (std::getenv("OPENBLAS_NUM_THREADS") || std::getenv("OMP_NUM_THREADS")) return;
    openblas_set_num_threads(1);
    if (blas_thread_shutdown_) blas_thread_shutdown_();
  });
}

/// At program start, not at the first LAPACK call: the spinning begins when OpenBLAS is loaded.
[[maybe_unused]] const bool kBlasSingleThreadedAtStart = (single_threaded_blas(), true);

int lhp2(const double* wr, const double* /*wi*/) { return *wr < 0.0 ? 1 : 0; }
int disk2(const double* wr, const double* wi) { return (*wr) * (*wr) + (*wi) * (*wi) < 1.0 ? 1 : 0; }
int none2(const double*, const double*) { return 0; }
int decaying_c2(const double* wr, const double* wi) {
  return *wr < -1e-10 * (1.0 + std::hypot(*wr, *wi)) ? 1 : 0;
}
int decaying_d2(const double* wr, const double* wi) { return std::hypot(*wr, *wi) < 1.0 - 1e-10 ? 1 : 0; }
// Generalized: lambda = (ar + i ai) / b. An infinite eigenvalue (b = 0) is never selected.
int lhp3(const double* ar, const double* /*ai*/, const double* b) { return *b != 0.0 && (*ar) * (*b) < 0.0 ? 1 : 0; }
int disk3(const double* ar, const double* ai, const double* b) {
  return (*ar) * (*ar) + (*ai) * (*ai) < (*b) * (*b) ? 1 : 0;
}
int none3(const double*, const double*, const double*) { return 0; }

}  // namespace

/// A NaN or an infinity is never handed to LAPACK: its routines then fail inside (DHSEQR's "illegal
/// value"), through whichever XERBLA the process resolved first (in a Python process numpy's, which
/// raises a Python exception from a thread without the GIL). The call is refused here the way XERBLA
/// would refuse it: INFO = -1 and the message take_lapack_error() returns.
namespace {
int refuse_non_finite(const char* routine, Vec& wr, Vec& wi) {
  lapack_error = fmt::format("LAPACK {} not called: its input has a NaN or an infinity", routine);
  wr.setConstant(NAN);
  wi.setConstant(NAN);
  return -1;
}
}  // namespace

int real_schur(Mat& A, Mat& U, Vec& wr, Vec& wi, Select sel, int& selected) {
  single_threaded_blas();
  const int n = static_cast<int>(A.rows());
  U.resize(n, n);
  wr.resize(n);
  wi.resize(n);
  selected = 0;
  if (!A.allFinite()) return refuse_non_finite("DGEES", wr, wi);
  const char jobvs = 'V', sort = sel == Select::kNone ? 'N' : 'S';
  lapack_select2 f = none2;
  switch (sel) {
    case Select::kOpenLeftHalfPlane: f = lhp2; break;
    case Select::kOpenUnitDisk: f = disk2; break;
    case Select::kClearlyDecayingContinuous: f = decaying_c2; break;
    case Select::kClearlyDecayingDiscrete: f = decaying_d2; break;
    case Select::kNone: break;
  }
  std::vector<int> bwork(static_cast<size_t>(n));
  int info = 0, lwork = -1;
  double wq = 0.0;
  selected = 0;
  dgees_(&jobvs, &sort, f, &n, A.data(), &n, &selected, wr.data(), wi.data(), U.data(), &n, &wq, &lwork, bwork.data(),
         &info, 1, 1);
  lwork = static_cast<int>(wq);
  std::vector<double> work(static_cast<size_t>(std::max(1, lwork)));
  dgees_(&jobvs, &sort, f, &n, A.data(), &n, &selected, wr.data(), wi.data(), U.data(), &n, work.data(), &lwork,
         bwork.data(), &info, 1, 1);
  return info;
}

int generalized_schur(Mat& A, Mat& B, Mat& Q, Mat& Z, Vec& alphar, Vec& alphai, Vec& beta, Select sel,
                      int& selected) {
  single_threaded_blas();
  const int n = static_cast<int>(A.rows());
  Q.resize(n, n);
  Z.resize(n, n);
  alphar.resize(n);
  alphai.resize(n);
  beta.resize(n);
  selected = 0;
  if (!A.allFinite() || !B.allFinite()) return refuse_non_finite("DGGES", alphar, alphai);
  const char v = 'V', sort = sel == Select::kNone ? 'N' : 'S';
  lapack_select3 f = sel == Select::kOpenLeftHalfPlane ? lhp3 : sel == Select::kOpenUnitDisk ? disk3 : none3;
  std::vector<int> bwork(static_cast<size_t>(n));
  int info = 0, lwork = -1;
  double wq = 0.0;
  selected = 0;
  dgges_(&v, &v, &sort, f, &n, A.data(), &n, B.data(), &n, &selected, alphar.data(), alphai.data(), beta.data(),
         Q.data(), &n, Z.data(), &n, &wq, &lwork, bwork.data(), &info, 1, 1, 1);
  lwork = static_cast<int>(wq);
  std::vector<double> work(static_cast<size_t>(std::max(1, lwork)));
  dgges_(&v, &v, &sort, f, &n, A.data(), &n, B.data(), &n, &selected, alphar.data(), alphai.data(), beta.data(),
         Q.data(), &n, Z.data(), &n, work.data(), &lwork, bwork.data(), &info, 1, 1, 1);
  return info;
}

int eigenvalues(const Mat& A, Vec& wr, Vec& wi) {
  single_threaded_blas();
  const int n = static_cast<int>(A.rows()), one = 1;
  Mat a = A;
  wr.resize(n);
  wi.resize(n);
  if (!A.allFinite()) return refuse_non_finite("DGEEV", wr, wi);
  const char no = 'N';
  double dummy = 0.0, wq = 0.0;
  int info = 0, lwork = -1;
  dgeev_(&no, &no, &n, a.data(), &n, wr.data(), wi.data(), &dummy, &one, &dummy, &one, &wq, &lwork, &info, 1, 1);
  lwork = static_cast<int>(wq);
  std::vector<double> work(static_cast<size_t>(std::max(1, lwork)));
  dgeev_(&no, &no, &n, a.data(), &n, wr.data(), wi.data(), &dummy, &one, &dummy, &one, work.data(), &lwork, &info, 1,
         1);
  return info;
}

int triangular_sylvester(bool t1, bool t2, int sign, const Mat& T1, const Mat& T2, Mat& C, double& scale) {
  single_threaded_blas();
  const int m = static_cast<int>(T1.rows()), n = static_cast<int>(T2.rows());
  const char a = t1 ? 'T' : 'N', b = t2 ? 'T' : 'N';
  if (!T1.allFinite() || !T2.allFinite() || !C.allFinite()) {
    Vec none;
    return refuse_non_finite("DTRSYL", none, none);
  }
  int info = 0;
  dtrsyl_(&a, &b, &sign, &m, &n, T1.data(), &m, T2.data(), &n, C.data(), &m, &scale, &info, 1, 1);
  return info;
}

}  // namespace flexarm::solvers
