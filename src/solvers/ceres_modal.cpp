// Ceres adapter for the modal output-error fit. The only file with Ceres headers for it.
#include <algorithm>
#include <chrono>
#include <mutex>
#include <vector>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <ceres/ceres.h>
#include <fmt/format.h>
#include <glog/logging.h>

#include "flexarm/identification/modal_fit.hpp"
#include "solvers/ceres_solve.hpp"
#include "solvers/scaled_jacobian.hpp"

namespace flexarm {
namespace {

/// Ceres reports through glog; the fit reports through its result. Only fatal messages pass.
void quiet_glog() {
  static std::once_flag once;
  std::call_once(once, [] { FLAGS_minloglevel = google::GLOG_FATAL; });
}

/// Free-run output error of the modal model over every experiment (segment), residuals one after the
/// other; parameter blocks: theta (with experiment 0's x0), then the x0 of experiments 1, 2, ...
struct OutputError {
  ModalLayout L;
  const std::vector<Experiment>* experiments;

  template <typename T>
  bool operator()(T const* const* params, T* res) const {
    using std::cos;
    using std::sin;
    const T* th = params[0];
    const int N = L.modes, m = L.inputs, p = L.outputs, n = 2 * N;
    std::vector<T> a11(N), a12(N), B(static_cast<size_t>(n * m)), C(static_cast<size_t>(p * n)), x(n), xn(n);
    for (int k = 0; k < N; ++k) {
      const int o = k * L.per_mode();
      const T r = modal_radius(th[o]);
      const T ang = modal_angle(th[o + 1]);
      a11[k] = r * cos(ang);
      a12[k] = r * sin(ang);  // A_k = [a11 -a12; a12 a11]
      B[static_cast<size_t>(2 * k)] = T(1.0);
      B[static_cast<size_t>(2 * k + 1)] = T(0.0);
      for (int j = 1; j < m; ++j) {
        B[static_cast<size_t>(j * n + 2 * k)] = th[o + 2 + 2 * (j - 1)];
        B[static_cast<size_t>(j * n + 2 * k + 1)] = th[o + 3 + 2 * (j - 1)];
      }
      const int oc = o + 2 + 2 * (m - 1);
      for (int c = 0; c < 2; ++c)
        for (int i = 0; i < p; ++i) C[static_cast<size_t>((2 * k + c) * p + i)] = th[oc + c * p + i];
    }
    const T* D = th + L.d_offset();
    Eigen::Index offset = 0;
    for (size_t e = 0; e < experiments->size(); ++e) {
      const Mat& u = (*experiments)[e].u;
      const Mat& y = (*experiments)[e].y;
      const T* x0 = e == 0 ? th + L.x0_offset() : params[e];
      for (int i = 0; i < n; ++i) x[static_cast<size_t>(i)] = x0[i];
      for (Eigen::Index t = 0; t < u.rows(); ++t) {
        for (int i = 0; i < p; ++i) {
          T yh = T(0.0);
          for (int s = 0; s < n; ++s) yh += C[static_cast<size_t>(s * p + i)] * x[static_cast<size_t>(s)];
          for (int j = 0; j < m; ++j) yh += D[j * p + i] * u(t, j);
          res[offset + t * p + i] = y(t, i) - yh;
        }
        for (int k = 0; k < N; ++k) {
          const T x1 = x[static_cast<size_t>(2 * k)], x2 = x[static_cast<size_t>(2 * k + 1)];
          xn[static_cast<size_t>(2 * k)] = a11[k] * x1 - a12[k] * x2;
          xn[static_cast<size_t>(2 * k + 1)] = a12[k] * x1 + a11[k] * x2;
        }
        for (int j = 0; j < m; ++j)
          for (int s = 0; s < n; ++s) xn[static_cast<size_t>(s)] += B[static_cast<size_t>(j * n + s)] * u(t, j);
        x.swap(xn);
      }
      offset += y.size();
    }
    return true;
  }
};

}  // namespace

ModalFit fit_modal_output_error(const ModalLayout& L, const std::vector<Experiment>& experiments, const Vec& theta0,
                                const std::vector<Vec>& extra_x0, const ModalFitOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  quiet_glog();
  ModalFit out;
  out.theta = theta0;
  out.extra_x0 = extra_x0;
  const int n = 2 * L.modes;
  if (experiments.empty()) {  // nothing to fit (size() - 1 below would wrap around)
    out.message = "no experiment to fit";
    return out;
  }
  out.extra_x0.resize(experiments.size() - 1, Vec::Zero(n));
  const int P = L.size();
  int R = 0;
  for (const auto& e : experiments) R += static_cast<int>(e.y.size());
  auto* cost = new ceres::DynamicAutoDiffCostFunction<OutputError, 8>(new OutputError{L, &experiments});
  cost->AddParameterBlock(P);
  std::vector<double*> blocks{out.theta.data()};
  for (auto& x0 : out.extra_x0) {
    cost->AddParameterBlock(n);
    blocks.push_back(x0.data());
  }
  cost->SetNumResiduals(R);
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, blocks);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = opt.function_tolerance;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.num_threads = 1;
  solvers::solve_silently(so, problem, out);
  const int Pall = P + static_cast<int>(out.extra_x0.size()) * n;
  const int dof = R - Pall;
  out.sigma = dof > 0 ? std::sqrt(2.0 * out.cost / dof) : NAN;
  if (opt.covariance && dof > 0) {
    // Covariance from the Jacobian at the solution, column-scaled (the parameters differ by orders of
    // magnitude: residues of 1e-6 m next to pole angles) before the rank test, so that a refusal means
    // a direction the data do not determine, not bad units.
    std::vector<double> res(static_cast<size_t>(R));
    using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    std::vector<RowMat> Jb;
    Jb.emplace_back(R, P);
    for (size_t e = 0; e < out.extra_x0.size(); ++e) Jb.emplace_back(R, n);
    std::vector<const double*> params(blocks.begin(), blocks.end());
    std::vector<double*> jac;
    for (auto& M : Jb) jac.push_back(M.data());
    if (cost->Evaluate(params.data(), res.data(), jac.data())) {
      Mat J(R, Pall);
      J.leftCols(P) = Jb[0];
      for (size_t e = 1; e < Jb.size(); ++e) J.middleCols(P + static_cast<Eigen::Index>(e - 1) * n, n) = Jb[e];
      const solvers::ScaledJacobian sj = solvers::analyse_jacobian(J);
      out.scaled_condition = sj.condition;
      if (sj.deficiency(1e-10) == 0) {
        out.covariance = sj.covariance(out.sigma).topLeftCorner(P, P);
      } else {
        // The undetermined combination, named by its largest components (in scaled units, where the
        // sizes compare).
        const Vec v = sj.V.col(Pall - 1);
        out.null_direction = v.cwiseQuotient(sj.scale);
        std::vector<int> order(static_cast<size_t>(Pall));
        for (int i = 0; i < Pall; ++i) order[static_cast<size_t>(i)] = i;
        std::sort(order.begin(), order.end(), [&](int a, int b) { return std::abs(v(a)) > std::abs(v(b)); });
        const int deficiency = sj.deficiency(1e-10);
        std::string combo;
        for (size_t k = 0; k < std::min<size_t>(4, order.size()); ++k) {
          const int i = order[k];
          if (std::abs(v(i)) < 0.1 * std::abs(v(order[0]))) break;
          const std::string name = i < P ? modal_parameter_name(L, i)
                                         : fmt::format("segment{}.x0[{}]", (i - P) / n + 2, (i - P) % n);
          combo += fmt::format("{}{:+.2f} {}", k ? " " : "", v(i), name);
        }
        out.covariance_note = fmt::format(
            "the Jacobian is rank deficient ({} of {} directions undetermined, column-scaled condition {:.3g}), "
            "e.g. the parameter combination {}: not identifiable from these data; no covariance",
            deficiency, Pall, out.scaled_condition, combo);
      }
    } else {
      out.covariance_note = "the Jacobian could not be evaluated at the solution: no covariance";
    }
  }
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

ModalFit fit_modal_output_error(const ModalLayout& L, const Mat& u, const Mat& y, const Vec& theta0,
                                const ModalFitOptions& opt) {
  return fit_modal_output_error(L, std::vector<Experiment>{{u, y}}, theta0, {}, opt);
}

}  // namespace flexarm
