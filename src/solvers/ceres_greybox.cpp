// Ceres adapter of the grey-box fit (identification/greybox_fit.hpp): multiple shooting with
// dynamic automatic differentiation through the RK4 simulation.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <glog/logging.h>

#include "flexarm/core/error.hpp"
#include "flexarm/identification/greybox_fit.hpp"
#include "solvers/ceres_solve.hpp"
#include "solvers/scaled_jacobian.hpp"

namespace flexarm {
namespace {

void quiet() {
  static std::once_flag once;
  std::call_once(once, [] { FLAGS_minloglevel = google::GLOG_FATAL; });
}

/// One shooting segment: samples [k0, k1) from its own initial state; the gap to the next segment's
/// initial state when `continuity`.
struct Segment {
  const GreyBoxModel* model;
  const GreyBoxData* data;
  const Mat* C;
  const Vec* out_scale;
  const Vec* state_scale;
  const Vec* param_scale;
  int k0, k1, substeps;
  bool continuity;
  double weight;

  template <class T>
  bool operator()(T const* const* p, T* r) const {
    const int np = model->np(), nx = model->nx();
    const auto ny = C->rows();
    std::vector<T> values(static_cast<size_t>(np));
    for (int i = 0; i < np; ++i) values[static_cast<size_t>(i)] = p[0][i] * (*param_scale)(i);
    VecT<T> x(nx);
    for (int i = 0; i < nx; ++i) x(i) = p[1][i];
    int at = 0;
    for (int k = k0; k < k1; ++k) {
      for (Eigen::Index o = 0; o < ny; ++o) {
        T yk = T(0.0);
        for (int i = 0; i < nx; ++i)
          if ((*C)(o, i) != 0.0) yk += (*C)(o, i) * x(i);
        r[at++] = (yk - data->y(k, o)) / (*out_scale)(o);
      }
      if (k + 1 < k1 || continuity) {
        const Vec2 tau(data->u(k, 0), data->u(k, 1));
        if (!model->step(values.data(), x, tau, data->dt, substeps)) return false;
      }
    }
    if (continuity)
      for (int i = 0; i < nx; ++i) r[at++] = weight * (x(i) - p[2][i]) / (*state_scale)(i);
    return true;
  }
};

/// Output error of a free run from x0 with the parameters fixed.
struct FreeRun {
  const GreyBoxModel* model;
  const GreyBoxData* data;
  const Mat* C;
  const Vec* out_scale;
  const Vec* values;
  int substeps;

  template <class T>
  bool operator()(T const* const* p, T* r) const {
    const int nx = model->nx();
    const auto ny = C->rows();
    std::vector<T> v(static_cast<size_t>(values->size()));
    for (Eigen::Index i = 0; i < values->size(); ++i) v[static_cast<size_t>(i)] = T((*values)(i));
    VecT<T> x(nx);
    for (int i = 0; i < nx; ++i) x(i) = p[0][i];
    int at = 0;
    for (Eigen::Index k = 0; k < data->y.rows(); ++k) {
      for (Eigen::Index o = 0; o < ny; ++o) {
        T yk = T(0.0);
        for (int i = 0; i < nx; ++i)
          if ((*C)(o, i) != 0.0) yk += (*C)(o, i) * x(i);
        r[at++] = (yk - data->y(k, o)) / (*out_scale)(o);
      }
      if (!model->step(v.data(), x, Vec2(data->u(k, 0), data->u(k, 1)), data->dt, substeps)) return false;
    }
    return true;
  }
};

Vec output_scales(const Mat& y) {
  Vec s(y.cols());
  for (Eigen::Index o = 0; o < y.cols(); ++o) {
    const double mean = y.col(o).mean();
    s(o) = std::sqrt((y.col(o).array() - mean).square().mean());
    if (!(s(o) > 0)) s(o) = 1.0;
  }
  return s;
}

}  // namespace

int greybox_substeps(const GreyBoxModel& model, double dt) {
  return std::max(1, static_cast<int>(std::ceil(dt * model.max_rate() / 0.5)));
}

Vec guess_greybox_state(const GreyBoxModel& model, const GreyBoxData& data, int k) {
  const int n = model.nq();
  Vec x = Vec::Zero(2 * n);
  const auto N = static_cast<int>(data.y.rows());
  const int a = std::max(0, k - 1), b = std::min(N - 1, k + 1);
  for (size_t o = 0; o < data.outputs.size(); ++o) {
    const auto& name = data.outputs[o];
    const auto c = static_cast<Eigen::Index>(o);
    const double v = data.y(k, c), rate = b > a ? (data.y(b, c) - data.y(a, c)) / ((b - a) * data.dt) : 0.0;
    if (name == "theta1" || name == "theta2") {
      const int j = name.back() - '1';
      x(j) = v;
      x(n + j) = rate;
    } else if (name == "dtheta1" || name == "dtheta2") {
      x(n + (name.back() - '1')) = v;
    } else if (name == "tip_defl1" || name == "tip_defl2") {
      const int link = name.back() - '1';
      if (model.nominal_model().n_modes(link) > 0) {
        const double phi = model.nominal_model().modes(link).phi_tip(0);
        const int d = model.nominal_model().delta_index(link, 0);
        x(d) = v / phi;
        x(n + d) = rate / phi;
      }
    }
  }
  return x;
}

std::optional<Mat> simulate_greybox(const GreyBoxModel& model, const Vec& values, const Vec& x0, const Mat& u,
                                    double dt, int substeps, const Mat& C) {
  Mat y(u.rows(), C.rows());
  Vec x = x0;
  for (Eigen::Index k = 0; k < u.rows(); ++k) {
    y.row(k) = (C * x).transpose();
    if (!model.step(values.data(), x, Vec2(u(k, 0), u(k, 1)), dt, substeps)) return std::nullopt;
  }
  return y;
}

Vec fit_greybox_initial_state(const GreyBoxModel& model, const Vec& values, const GreyBoxData& data, int substeps) {
  quiet();
  const Mat C = model.output_matrix(data.outputs);
  const Vec scale = output_scales(data.y);
  Vec x0 = guess_greybox_state(model, data, 0);
  auto* cost = new ceres::DynamicAutoDiffCostFunction<FreeRun, 4>(new FreeRun{&model, &data, &C, &scale, &values, substeps});
  cost->AddParameterBlock(model.nx());
  cost->SetNumResiduals(static_cast<int>(data.y.size()));
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, x0.data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 50;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return x0;
}

GreyBoxFit fit_greybox(const GreyBoxModel& model, const GreyBoxData& data, const Vec& start,
                       const GreyBoxFitOptions& opt) {
  quiet();
  const auto t0 = std::chrono::steady_clock::now();
  const int np = model.np(), nx = model.nx();
  const auto N = static_cast<int>(data.y.rows());
  FLEXARM_CHECK(start.size() == np, "fit_greybox: start has the wrong size");
  FLEXARM_CHECK(data.u.rows() == N && data.u.cols() == 2, "fit_greybox: u must be N x 2");
  const int L = std::max(2, opt.segment_samples);
  if (N < L) throw InputError(fmt::format("the record has {} samples, fewer than one segment ({})", N, L));
  GreyBoxFit out;
  out.substeps = opt.substeps > 0 ? opt.substeps : greybox_substeps(model, data.dt);
  const Mat C = model.output_matrix(data.outputs);
  out.output_scale = output_scales(data.y);

  // Segments: [k0, k0 + L), the last one takes the remainder.
  std::vector<int> cuts;
  for (int k = 0; k + L <= N; k += L) cuts.push_back(k);
  const int S = static_cast<int>(cuts.size());
  cuts.push_back(N);
  out.segment_states.resize(static_cast<size_t>(S));
  for (int s = 0; s < S; ++s) out.segment_states[static_cast<size_t>(s)] = guess_greybox_state(model, data, cuts[static_cast<size_t>(s)]);
  // Spread of each state component over the guesses (joint and deflection groups floored).
  Vec state_scale(nx);
  for (int i = 0; i < nx; ++i) {
    double m = 0.0, m2 = 0.0;
    for (const auto& x : out.segment_states) {
      m += x(i);
      m2 += x(i) * x(i);
    }
    m /= S;
    state_scale(i) = std::sqrt(std::max(0.0, m2 / S - m * m));
  }
  const int n = model.nq();
  for (int half = 0; half < 2; ++half) {  // positions, then rates: floor each at 1e-3 of its group's largest
    const double joints = state_scale.segment(half * n, 2).maxCoeff();
    const double defl = n > 2 ? state_scale.segment(half * n + 2, n - 2).maxCoeff() : 0.0;
    for (int i = 0; i < n; ++i) {
      const int k = half * n + i;
      const double group = i < 2 ? joints : defl;
      state_scale(k) = std::max(state_scale(k), std::max(1e-3 * group, 1e-12));
    }
  }

  Vec param_scale(np), z(np);
  for (int i = 0; i < np; ++i) {
    param_scale(i) = model.parameters()[static_cast<size_t>(i)].scale;
    z(i) = start(i) / param_scale(i);
  }
  ceres::Problem problem;
  for (int s = 0; s < S; ++s) {
    const bool cont = s + 1 < S;
    auto* f = new Segment{&model, &data, &C, &out.output_scale, &state_scale, &param_scale,
                          cuts[static_cast<size_t>(s)], cuts[static_cast<size_t>(s) + 1], out.substeps, cont,
                          opt.continuity_weight};
    auto* cost = new ceres::DynamicAutoDiffCostFunction<Segment, 4>(f);
    cost->AddParameterBlock(np);
    cost->AddParameterBlock(nx);
    std::vector<double*> blocks{z.data(), out.segment_states[static_cast<size_t>(s)].data()};
    if (cont) {
      cost->AddParameterBlock(nx);
      blocks.push_back(out.segment_states[static_cast<size_t>(s) + 1].data());
    }
    const int rows = (cuts[static_cast<size_t>(s) + 1] - cuts[static_cast<size_t>(s)]) * static_cast<int>(C.rows()) +
                     (cont ? nx : 0);
    cost->SetNumResiduals(rows);
    problem.AddResidualBlock(cost, nullptr, blocks);
  }
  for (int i = 0; i < np; ++i) {
    const auto& g = model.parameters()[static_cast<size_t>(i)];
    problem.SetParameterLowerBound(z.data(), i, g.lower / param_scale(i));
    problem.SetParameterUpperBound(z.data(), i, g.upper / param_scale(i));
  }
  ceres::Solver::Options so;
  if (opt.linear_solver == "dense_qr") {
    so.linear_solver_type = ceres::DENSE_QR;
  } else if (opt.linear_solver == "dense_schur") {
    so.linear_solver_type = ceres::DENSE_SCHUR;
  } else if (opt.linear_solver == "sparse_schur") {
    so.linear_solver_type = ceres::SPARSE_SCHUR;
  } else {
    // (ITERATIVE_SCHUR with SCHUR_JACOBI was measured too: 200 iterations without converging, 5 % off.)
    throw InputError(fmt::format("option linear_solver: '{}' is not dense_qr, dense_schur or sparse_schur", opt.linear_solver));
  }
  // Schur solvers: Ceres picks the eliminated blocks (an independent set of segment states: every other
  // segment, as neighbours share a continuity residual); the parameters and the rest form the reduced system.
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-10;
  so.num_threads = static_cast<int>(std::max(1u, opt.threads));
  struct Progress : ceres::IterationCallback {
    const std::function<void(int, double)>* report;
    ceres::CallbackReturnType operator()(const ceres::IterationSummary& it) override {
      (*report)(it.iteration, it.cost);
      return ceres::SOLVER_CONTINUE;
    }
  } progress;
  progress.report = &opt.on_iteration;
  if (opt.on_iteration) so.callbacks.push_back(&progress);
  solvers::solve_silently(so, problem, out);
  out.values = z.cwiseProduct(param_scale);
  out.sigma = Vec::Constant(np, std::nan(""));

  // Jacobian at the solution: residual statistics, continuity, covariance, identifiability.
  std::vector<double> res;
  ceres::CRSMatrix crs;
  ceres::Problem::EvaluateOptions eo;
  eo.num_threads = so.num_threads;
  if (!problem.Evaluate(eo, nullptr, &res, nullptr, &crs)) {
    out.covariance_note = "the Jacobian could not be evaluated at the solution: no covariance";
  } else {
    const int R = crs.num_rows, P = crs.num_cols;
    // Output residuals vs continuity residuals: the last nx rows of every segment but the last.
    double ssr = 0.0;
    int rows = 0, at = 0;
    for (int s = 0; s < S; ++s) {
      const int m = (cuts[static_cast<size_t>(s) + 1] - cuts[static_cast<size_t>(s)]) * static_cast<int>(C.rows());
      for (int i = 0; i < m; ++i) ssr += res[static_cast<size_t>(at + i)] * res[static_cast<size_t>(at + i)];
      rows += m;
      at += m;
      if (s + 1 < S) {
        for (int i = 0; i < nx; ++i) out.max_continuity_gap = std::max(out.max_continuity_gap, std::abs(res[static_cast<size_t>(at + i)]));
        at += nx;
      }
    }
    const int dof = rows - P;
    out.residual_sigma = dof > 0 ? std::sqrt(ssr / dof) : std::nan("");
    if (opt.covariance && dof > 0) {
      Mat J = Mat::Zero(R, P);
      for (int r = 0; r < R; ++r)
        for (int k = crs.rows[static_cast<size_t>(r)]; k < crs.rows[static_cast<size_t>(r) + 1]; ++k)
          J(r, crs.cols[static_cast<size_t>(k)]) = crs.values[static_cast<size_t>(k)];
      // Ceres orders the columns by parameter block as added: z first (it is in every block).
      const solvers::ScaledJacobian a = solvers::analyse_jacobian(J);
      const Vec& sv = a.singular;
      const Mat& V = a.V;
      out.scaled_condition = a.condition;
      // The parameter combinations the data determine worst: the smallest singular directions whose
      // parameter part is not negligible.
      for (int k = P - 1; k >= 0 && out.weak_directions.size() < 2; --k) {
        const Vec v = V.col(k);
        const double pn = v.head(np).norm();
        if (pn < 0.3) continue;
        std::string combo;
        for (int i = 0; i < np; ++i)
          if (std::abs(v(i)) >= 0.1 * pn)
            combo += fmt::format("{}{:+.2f} {}", combo.empty() ? "" : " ", v(i) / pn, model.parameters()[static_cast<size_t>(i)].key);
        out.weak_directions.push_back(fmt::format("{} (scaled singular value {:.3g} of {:.3g}{})", combo, sv(k), sv(0),
                                                  sv(k) <= 1e-8 * sv(0) ? ": not identifiable from these data" : ""));
      }
      if (a.deficiency(1e-10) == 0) {
        Mat cov = a.covariance(out.residual_sigma).topLeftCorner(np, np);
        cov = param_scale.asDiagonal() * cov * param_scale.asDiagonal();  // z -> values
        out.sigma = cov.diagonal().cwiseSqrt();
        out.correlation = cov.array() / (out.sigma * out.sigma.transpose()).array();
      } else {
        out.covariance_note = fmt::format(
            "the Jacobian is rank deficient ({} of {} directions undetermined, column-scaled condition {:.3g}): no "
            "covariance", a.deficiency(1e-10), P, out.scaled_condition);
      }
    }
  }
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace flexarm
