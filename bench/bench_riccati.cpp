// CARE speed: flexarm's default (auto: QZ and Schur, each refined and certified) and its single
// direct methods, against SLICOT's SB02MD (Schur) and SB02OD (generalized Schur) in the same run, on
// random dense problems and the CAREX 4.2 heat-flow problems. SLICOT is linked only here.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>
#include <vector>

#include <Eigen/Cholesky>

#include "flexarm/riccati_job/riccati_input.hpp"
#include "flexarm/riccati/riccati.hpp"

extern "C" {
void sb02md_(const char* dico, const char* hinv, const char* uplo, const char* scal, const char* sort, const int* n,
             double* a, const int* lda, double* g, const int* ldg, double* q, const int* ldq, double* rcond, double* wr,
             double* wi, double* s, const int* lds, double* u, const int* ldu, int* iwork, double* dwork,
             const int* ldwork, int* bwork, int* info, size_t, size_t, size_t, size_t, size_t);
void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo, const char* jobl, const char* sort,
             const int* n, const int* m, const int* p, double* a, const int* lda, double* b, const int* ldb, double* q,
             const int* ldq, double* r, const int* ldr, double* l, const int* ldl, double* rcond, double* x,
             const int* ldx, double* alfar, double* alfai, double* beta, double* s, const int* lds, double* t,
             const int* ldt, double* u, const int* ldu, const double* tol, int* iwork, double* dwork, const int* ldwork,
             int* bwork, int* info, size_t, size_t, size_t, size_t, size_t, size_t);
}

namespace {

using namespace flexarm;

RiccatiProblem random_problem(int n, int m) {
  std::mt19937 g(static_cast<unsigned>(n * 31 + m));
  std::normal_distribution<double> d;
  RiccatiProblem p;
  p.A = Mat::NullaryExpr(n, n, [&] { return d(g); });
  p.B = Mat::NullaryExpr(n, m, [&] { return d(g); });
  const Mat C = Mat::NullaryExpr(n, n, [&] { return d(g); });
  p.Q = C.transpose() * C / n + Mat::Identity(n, n);
  p.R = Mat::Identity(m, m);
  return p;
}

RiccatiProblem heat_flow(int n) {
  const auto f = std::filesystem::path(FLEXARM_SHARED_DATA_DIR) / "riccati" / "carex" /
                 (n == 100 ? "carex_4_2_n100_default.json" : "carex_4_2_n" + std::to_string(n) + ".json");
  if (!std::filesystem::exists(f)) return {};
  return load_riccati_input(f.string()).problem;
}

void flexarm_solve(benchmark::State& st, const RiccatiProblem& p, RiccatiMethod m, bool refine = true) {
  if (p.A.size() == 0) {
    st.SkipWithError("data not found");
    return;
  }
  RiccatiOptions o;
  o.method = m;
  o.refine = refine;
  RiccatiResult r;
  for (auto _ : st) r = solve_riccati(p, o);
  st.counters["residual"] = r.residual_rel;
  if (!r.ok()) st.SkipWithError(r.message.c_str());
}

void sb02md(benchmark::State& st, const RiccatiProblem& p) {
  if (p.A.size() == 0) {
    st.SkipWithError("data not found");
    return;
  }
  const int n = static_cast<int>(p.A.rows()), n2 = 2 * n, ldw = std::max(2, 6 * n);
  const Mat G0 = p.B * p.R.ldlt().solve(p.B.transpose());
  std::vector<double> wr(n2), wi(n2), S(n2 * n2), U(n2 * n2), dw(ldw);
  std::vector<int> iw(n2), bw(n2);
  double rcond = 0;
  int info = 0;
  Mat A, G, Q;
  for (auto _ : st) {
    A = p.A;
    G = G0;
    Q = p.Q;
    sb02md_("C", "D", "U", "G", "S", &n, A.data(), &n, G.data(), &n, Q.data(), &n, &rcond, wr.data(), wi.data(),
            S.data(), &n2, U.data(), &n2, iw.data(), dw.data(), &ldw, bw.data(), &info, 1, 1, 1, 1, 1);
  }
  Q = Q.triangularView<Eigen::Upper>().toDenseMatrix() + Mat(Q.triangularView<Eigen::StrictlyUpper>()).transpose();
  st.counters["residual"] = riccati_residual(p, Q);
  if (info != 0) st.SkipWithError("SB02MD INFO != 0");
}

void sb02od(benchmark::State& st, const RiccatiProblem& p) {
  if (p.A.size() == 0) {
    st.SkipWithError("data not found");
    return;
  }
  const int n = static_cast<int>(p.A.rows()), m = static_cast<int>(p.B.cols()), pp = 1, n2 = 2 * n,
            nm = 2 * n + m;
  const int ldw = std::max({7 * (2 * n + 1) + 16, 16 * n, 2 * n + m, 3 * m}) + 8 * nm;
  std::vector<double> ar(n2), ai(n2), be(n2), S(nm * nm), T(nm * n2), U(n2 * n2), dw(ldw), L(n * m, 0.0);
  std::vector<int> iw(std::max({1, m, n2})), bw(n2);
  double rcond = 0, tol = 0;
  int info = 0;
  Mat A, B, Q, R, X(n, n);
  for (auto _ : st) {
    A = p.A;
    B = p.B;
    Q = p.Q;
    R = p.R;
    sb02od_("C", "B", "N", "U", "Z", "S", &n, &m, &pp, A.data(), &n, B.data(), &n, Q.data(), &n, R.data(), &m,
            L.data(), &n, &rcond, X.data(), &n, ar.data(), ai.data(), be.data(), S.data(), &nm, T.data(), &nm, U.data(),
            &n2, &tol, iw.data(), dw.data(), &ldw, bw.data(), &info, 1, 1, 1, 1, 1, 1);
  }
  st.counters["residual"] = riccati_residual(p, X);
  if (info != 0) st.SkipWithError("SB02OD INFO != 0");
}

/// The certified residual (double-double, core/dd_matrix) of the solution against a plain double
/// evaluation of the same CARE residual, side by side: what certification costs per evaluation.
void certified_residual(benchmark::State& st, const RiccatiProblem& p) {
  const RiccatiResult r = solve_riccati(p);
  if (!r.ok()) {
    st.SkipWithError(r.message.c_str());
    return;
  }
  double res = 0;
  for (auto _ : st) benchmark::DoNotOptimize(res = riccati_residual(p, r.X));
  st.counters["residual"] = res;
}

void double_residual(benchmark::State& st, const RiccatiProblem& p) {
  const RiccatiResult r = solve_riccati(p);
  if (!r.ok()) {
    st.SkipWithError(r.message.c_str());
    return;
  }
  const Eigen::LDLT<Mat> Rf(p.R);
  double res = 0;
  for (auto _ : st) {
    const Mat F = r.X * p.B;
    const Mat AX = p.A.transpose() * r.X;
    const Mat Res = p.Q + AX + AX.transpose() - F * Rf.solve(F.transpose());
    benchmark::DoNotOptimize(res = Res.norm() / r.X.norm());
  }
  st.counters["residual"] = res;
}

#define FLEXARM_RICCATI_BENCH(label, make)                                                                       \
  BENCHMARK_CAPTURE(flexarm_solve, label##_auto, make, RiccatiMethod::kAuto)->Unit(benchmark::kMicrosecond);    \
  BENCHMARK_CAPTURE(flexarm_solve, label##_schur, make, RiccatiMethod::kSchur)->Unit(benchmark::kMicrosecond);  \
  BENCHMARK_CAPTURE(flexarm_solve, label##_schur_unrefined, make, RiccatiMethod::kSchur, false)                    \
      ->Unit(benchmark::kMicrosecond);                                                                           \
  BENCHMARK_CAPTURE(flexarm_solve, label##_qz, make, RiccatiMethod::kQz)->Unit(benchmark::kMicrosecond);        \
  BENCHMARK_CAPTURE(sb02md, label##_SB02MD, make)->Unit(benchmark::kMicrosecond);                               \
  BENCHMARK_CAPTURE(sb02od, label##_SB02OD, make)->Unit(benchmark::kMicrosecond);                               \
  BENCHMARK_CAPTURE(certified_residual, label##_residual_dd, make)->Unit(benchmark::kMicrosecond);              \
  BENCHMARK_CAPTURE(double_residual, label##_residual_double, make)->Unit(benchmark::kMicrosecond);

FLEXARM_RICCATI_BENCH(heat4, heat_flow(4))
FLEXARM_RICCATI_BENCH(heat12, heat_flow(12))
FLEXARM_RICCATI_BENCH(heat100, heat_flow(100))
FLEXARM_RICCATI_BENCH(random4, random_problem(4, 2))
FLEXARM_RICCATI_BENCH(random12, random_problem(12, 3))
FLEXARM_RICCATI_BENCH(random50, random_problem(50, 5))
FLEXARM_RICCATI_BENCH(random100, random_problem(100, 10))
FLEXARM_RICCATI_BENCH(random200, random_problem(200, 10))

}  // namespace
