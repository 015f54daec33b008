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
#include "flexarm/model/arm_dynamics.hpp"
#include "solvers/ceres_solve.hpp"
#include "solvers/scaled_jacobian.hpp"

namespace flexarm {
namespace {

void quiet() {
  static std::once_flag once;
  std::call_once(once, [] { FLAGS_minloglevel = google::GLOG_FATAL; });
}

/// One shooting segment: samples [k0, k1) from its own initial state x0; the gap to the next
/// segment's initial state x1 when `continuity`. Parameter blocks: z (the scaled parameters), x0, and x1
/// when continuity; x1 enters the gap linearly, so its Jacobian is written directly. The derivatives:
/// analytic sensitivities through RK4 (run_analytic, the default), or forward-mode, one pass of a
/// fixed-size Jet whose directions are only those asked for (z's and x0's; none for a block Ceres holds
/// constant). Ceres's DynamicAutoDiffCostFunction with stride 4, used before, ran the segment
/// ⌈(np + 2 nx) / 4⌉ times with x1's directions included; on the 3 s / 1 ms De Luca record with dense
/// QR an iteration took 0.30 s with it and 0.25 s with the fixed Jet (the QR dominated); the analytic
/// route is 2.4x faster than the fixed Jet over the whole job (bench_greybox, docs/IDENTIFICATION.md).
class SegmentCost final : public ceres::CostFunction {
 public:
  struct Data {
    const GreyBoxModel* model;
    const GreyBoxData* data;
    const Mat* C;
    const Vec* out_scale;
    const Vec* state_scale;  ///< continuity only
    const Vec* param_scale;
    int k0, k1, substeps;
    bool continuity;
    const double* weight;  ///< of the continuity residuals (the fit raises it in stages)
    bool jets{false};      ///< derivatives by Jets through the templated model (else analytic)
  };

  explicit SegmentCost(const Data& d) : d_(d) {
    mutable_parameter_block_sizes()->push_back(d.model->np());
    mutable_parameter_block_sizes()->push_back(d.model->nx());
    if (d.continuity) mutable_parameter_block_sizes()->push_back(d.model->nx());
    set_num_residuals((d.k1 - d.k0) * static_cast<int>(d.C->rows()) + (d.continuity ? d.model->nx() : 0));
  }

  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const bool dz = J && J[0], dx = J && J[1];
    const int np = d_.model->np(), nx = d_.model->nx();
    const int dirs = (dz ? np : 0) + (dx ? nx : 0);
    bool ok = false;
    if (!d_.jets) {
      ok = run_analytic(p, r, J, dz, dx);
    } else if (dirs == 0) {
      ok = run<double>(p, r, J, dz, dx);
    } else if (dirs <= 8) {
      ok = run<ceres::Jet<double, 8>>(p, r, J, dz, dx);
    } else if (dirs <= 16) {
      ok = run<ceres::Jet<double, 16>>(p, r, J, dz, dx);
    } else {
      static_assert(7 + 2 * 2 * kMaxCoordinates <= 48, "Jet capacity");
      ok = dirs <= 32 ? run<ceres::Jet<double, 32>>(p, r, J, dz, dx) : run<ceres::Jet<double, 48>>(p, r, J, dz, dx);
    }
    if (!ok) return false;
    if (d_.continuity && J && J[2]) {  // d gap / d x1 = -weight / state_scale (diagonal)
      const int rows = num_residuals(), first = rows - nx;
      std::fill(J[2], J[2] + static_cast<size_t>(rows) * static_cast<size_t>(nx), 0.0);
      for (int i = 0; i < nx; ++i) J[2][(first + i) * nx + i] = -*d_.weight / (*d_.state_scale)(i);
    }
    return true;
  }

 private:
  template <class T>
  static double value_of(const T& t) {
    if constexpr (std::is_same_v<T, double>) return t; else return t.a;
  }

  /// The segment in scalar T: T = double for the residuals alone, a Jet for the Jacobians of z (when dz)
  /// and x0 (when dx), in that order of its directions.
  template <class T>
  bool run(double const* const* p, double* r, double** J, bool dz, bool dx) const {
    const int np = d_.model->np(), nx = d_.model->nx();
    const auto ny = d_.C->rows();
    const int ox = dz ? np : 0;  // first direction of x0
    T values[8];
    for (int i = 0; i < np; ++i) {
      values[i] = T(p[0][i] * (*d_.param_scale)(i));
      if constexpr (!std::is_same_v<T, double>)
        if (dz) values[i].v[i] = (*d_.param_scale)(i);
    }
    StateVecT<T> x(nx);
    for (int i = 0; i < nx; ++i) {
      x(i) = T(p[1][i]);
      if constexpr (!std::is_same_v<T, double>)
        if (dx) x(i).v[ox + i] = 1.0;
    }
    // Residual `row` = t: its value and its derivative row in the blocks asked for.
    auto put = [&](int row, const T& t) {
      r[row] = value_of(t);
      if constexpr (!std::is_same_v<T, double>) {
        if (dz)
          for (int i = 0; i < np; ++i) J[0][row * np + i] = t.v[i];
        if (dx)
          for (int i = 0; i < nx; ++i) J[1][row * nx + i] = t.v[ox + i];
      }
    };
    int at = 0;
    for (int k = d_.k0; k < d_.k1; ++k) {
      for (Eigen::Index o = 0; o < ny; ++o) {
        T yk = T(0.0);
        for (int i = 0; i < nx; ++i)
          if ((*d_.C)(o, i) != 0.0) yk += (*d_.C)(o, i) * x(i);
        put(at++, (yk - d_.data->y(k, o)) / (*d_.out_scale)(o));
      }
      if (k + 1 < d_.k1 || d_.continuity) {
        const Vec2 tau(d_.data->u(k, 0), d_.data->u(k, 1));
        if (!d_.model->step(values, x, tau, d_.data->dt, d_.substeps)) return false;
      }
    }
    if (d_.continuity)
      for (int i = 0; i < nx; ++i) put(at++, *d_.weight * (x(i) - p[2][i]) / (*d_.state_scale)(i));
    return true;
  }

  /// The segment in double with the sensitivities S = d x / d[z, x0] propagated through each RK4 stage
  /// exactly (the derivative of the discrete map): K_i = A(x_i) S_i + F(x_i) dp/dz, with A = ∂f/∂x and
  /// F = ∂f/∂p analytic (GreyBoxModel::jacobians). The same residuals and Jacobians as the Jets to
  /// rounding, several times faster (bench_greybox).
  bool run_analytic(double const* const* p, double* r, double** J, bool dz, bool dx) const {
    const GreyBoxModel& m = *d_.model;
    const int np = m.np(), nx = m.nx();
    const auto ny = d_.C->rows();
    double values[8];
    for (int i = 0; i < np; ++i) values[i] = p[0][i] * (*d_.param_scale)(i);
    const GreyBoxModel::Point pt = m.point(values);
    GreyBoxModel::Workspace ws(m);
    const int ox = dz ? np : 0, nc = ox + (dx ? nx : 0);
    const bool sens = nc > 0;
    Vec x = Eigen::Map<const Vec>(p[1], nx), xt(nx), k1, k2, k3, k4;
    Mat S = Mat::Zero(nx, nc), St(nx, nc), K1(nx, nc), K2(nx, nc), K3(nx, nc), K4(nx, nc), A(nx, nx), F(nx, np);
    if (dx) S.rightCols(nx).setIdentity();
    const Vec& ps = *d_.param_scale;
    auto f = [&](const Vec& xs, const Mat& Ss, const Vec2& tau, Vec& kk, Mat& KK) {
      if (!m.jacobians(pt, xs, tau, ws, kk, sens ? &A : nullptr, dz ? &F : nullptr)) return false;
      if (sens) {
        KK.noalias() = A * Ss;
        if (dz) KK.leftCols(np).noalias() += F * ps.asDiagonal();
      }
      return true;
    };
    auto put = [&](int row, double value, const Eigen::Ref<const Eigen::RowVectorXd>& grad) {
      r[row] = value;
      if (dz)
        for (int i = 0; i < np; ++i) J[0][row * np + i] = grad(i);
      if (dx)
        for (int i = 0; i < nx; ++i) J[1][row * nx + i] = grad(ox + i);
    };
    Eigen::RowVectorXd g(nc);
    const double h = d_.data->dt / d_.substeps;
    int at = 0;
    for (int k = d_.k0; k < d_.k1; ++k) {
      for (Eigen::Index o = 0; o < ny; ++o) {
        const double so = (*d_.out_scale)(o);
        if (sens) g.noalias() = d_.C->row(o) * S / so;
        put(at++, (d_.C->row(o).dot(x) - d_.data->y(k, o)) / so, g);
      }
      if (k + 1 < d_.k1 || d_.continuity) {
        const Vec2 tau(d_.data->u(k, 0), d_.data->u(k, 1));
        for (int sub = 0; sub < d_.substeps; ++sub) {
          if (!f(x, S, tau, k1, K1)) return false;
          xt = x + (0.5 * h) * k1;
          if (sens) St = S + (0.5 * h) * K1;
          if (!f(xt, St, tau, k2, K2)) return false;
          xt = x + (0.5 * h) * k2;
          if (sens) St = S + (0.5 * h) * K2;
          if (!f(xt, St, tau, k3, K3)) return false;
          xt = x + h * k3;
          if (sens) St = S + h * K3;
          if (!f(xt, St, tau, k4, K4)) return false;
          x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
          if (sens) S += (h / 6.0) * (K1 + 2.0 * K2 + 2.0 * K3 + K4);
        }
      }
    }
    if (d_.continuity)
      for (int i = 0; i < nx; ++i) {
        const double w = *d_.weight / (*d_.state_scale)(i);
        if (sens) g = w * S.row(i);
        put(at++, w * (x(i) - p[2][i]), g);
      }
    return true;
  }

  Data d_;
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

Vec fit_greybox_initial_state(const GreyBoxModel& model, const Vec& values, const GreyBoxData& data, int substeps,
                              const Vec& guess) {
  quiet();
  const Mat C = model.output_matrix(data.outputs);
  const Vec scale = output_scales(data.y);
  const Vec ones = Vec::Ones(model.np());
  Vec z = values, x0 = guess.size() == model.nx() ? guess : guess_greybox_state(model, data, 0);
  // On growing windows from the start (50, 200, 800, … samples, then all): the guess (rates by
  // differences of noisy samples) is fitted where the free run cannot yet drift far, and every longer
  // window starts near its optimum (from the guess directly, a 5 %-noise record's 1.5 s free run left
  // the model's range).
  const int N = static_cast<int>(data.y.rows());
  for (int len = guess.size() == model.nx() ? N : std::min(N, 50);; len = std::min(N, 4 * len)) {
    ceres::Problem problem;
    problem.AddResidualBlock(new SegmentCost({&model, &data, &C, &scale, nullptr, &ones, 0, len, substeps, false, nullptr, false}),
                             nullptr, z.data(), x0.data());
    problem.SetParameterBlockConstant(z.data());
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 50;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (len == N) break;
  }
  return x0;
}

namespace {

/// Segment starts [k0, k0 + L), the last one taking the remainder; the last entry is N.
std::vector<int> segment_cuts(int N, int L) {
  std::vector<int> cuts;
  for (int k = 0; k + L <= N; k += L) cuts.push_back(k);
  cuts.push_back(N);
  return cuts;
}

/// Spread of each state component over the segments' states; positions, then rates, floored at 1e-3
/// of their group's largest (joints, deflections).
Vec spread_state_scales(const std::vector<Vec>& states, int nq) {
  const auto nx = states.front().size();
  const double S = static_cast<double>(states.size());
  Vec scale(nx);
  for (Eigen::Index i = 0; i < nx; ++i) {
    double m = 0.0, m2 = 0.0;
    for (const auto& x : states) {
      m += x(i);
      m2 += x(i) * x(i);
    }
    m /= S;
    scale(i) = std::sqrt(std::max(0.0, m2 / S - m * m));
  }
  for (int half = 0; half < 2; ++half) {
    const double joints = scale.segment(half * nq, 2).maxCoeff();
    const double defl = nq > 2 ? scale.segment(half * nq + 2, nq - 2).maxCoeff() : 0.0;
    for (int i = 0; i < nq; ++i) {
      const int k = half * nq + i;
      const double group = i < 2 ? joints : defl;
      scale(k) = std::max(scale(k), std::max(1e-3 * group, 1e-12));
    }
  }
  return scale;
}

/// The stages' solver: the linear solver asked for (Schur solvers: Ceres picks the eliminated blocks,
/// an independent set of segment states — every other segment, as neighbours share a continuity
/// residual), threads, gradient tolerance.
ceres::Solver::Options stage_options(const GreyBoxFitOptions& opt) {
  ceres::Solver::Options so;
  if (opt.linear_solver == "dense_qr") {
    so.linear_solver_type = ceres::DENSE_QR;
  } else if (opt.linear_solver == "dense_schur") {
    so.linear_solver_type = ceres::DENSE_SCHUR;
  } else if (opt.linear_solver == "sparse_schur") {
    so.linear_solver_type = ceres::SPARSE_SCHUR;
  } else {
    FLEXARM_CHECK(false, "stage_options: the linear solver is checked by GreyBoxFitOptions::invalid_reason");
  }
  so.gradient_tolerance = 1e-14;
  so.num_threads = static_cast<int>(std::max(1u, opt.threads));
  return so;
}

/// Reports each iteration (stage, iteration, cost) and aborts the solve when asked to stop.
struct Progress : ceres::IterationCallback {
  const std::function<void(int, int, double)>* report{nullptr};
  const std::atomic<bool>* stop{nullptr};
  int stage{0};
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& it) override {
    if (*report) (*report)(stage, it.iteration, it.cost);
    return stop && stop->load(std::memory_order_relaxed) ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
};

/// The multiple-shooting problem of one fit: its segments, scales and the parameters held at a bound.
struct ShootingFit {
  ShootingFit(const GreyBoxModel& m, const GreyBoxData& d, const GreyBoxFitOptions& o, std::vector<int> segment_starts)
      : model(m), data(d), opt(o), C(m.output_matrix(d.outputs)), cuts(std::move(segment_starts)),
        S(static_cast<int>(cuts.size()) - 1), np(m.np()), nx(m.nx()) {}
  const GreyBoxModel& model;
  const GreyBoxData& data;
  const GreyBoxFitOptions& opt;
  Mat C;
  std::vector<int> cuts;
  int S{0}, np{0}, nx{0};
  Vec param_scale, state_scale, z;
  double weight{1.0};
  std::vector<int> pinned;
  ceres::Problem problem;

  SegmentCost* segment(GreyBoxFit& out, int s, bool cont) {
    return new SegmentCost({&model, &data, &C, &out.output_scale, &state_scale, &param_scale, cuts[static_cast<size_t>(s)],
                            cuts[static_cast<size_t>(s) + 1], out.substeps, cont, &weight, opt.derivatives == "jets"});
  }
  int output_rows(int s) const {
    return (cuts[static_cast<size_t>(s) + 1] - cuts[static_cast<size_t>(s)]) * static_cast<int>(C.rows());
  }

  /// The guessed states (rates by differences of noisy samples) are far from any trajectory: each
  /// segment's initial state is first fitted to its own samples with the parameters held at the start
  /// (independent small problems, nearly linear), so that the joint fit begins where every segment
  /// follows its data and the continuity gaps are the start parameters' error alone.
  void fit_segment_states_alone(GreyBoxFit& out) {
    ceres::Problem pre;
    for (int s = 0; s < S; ++s)
      pre.AddResidualBlock(segment(out, s, false), nullptr, z.data(), out.segment_states[static_cast<size_t>(s)].data());
    pre.SetParameterBlockConstant(z.data());
    ceres::Solver::Options po;
    po.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    po.max_num_iterations = 20;
    po.num_threads = static_cast<int>(std::max(1u, opt.threads));
    po.logging_type = ceres::SILENT;
    ceres::Solver::Summary ps;
    ceres::Solve(po, &pre, &ps);
  }

  void build(GreyBoxFit& out) {
    for (int s = 0; s < S; ++s) {
      const bool cont = s + 1 < S;
      std::vector<double*> blocks{z.data(), out.segment_states[static_cast<size_t>(s)].data()};
      if (cont) blocks.push_back(out.segment_states[static_cast<size_t>(s) + 1].data());
      problem.AddResidualBlock(segment(out, s, cont), nullptr, blocks);
    }
    for (int i = 0; i < np; ++i) {
      const auto& g = model.parameters()[static_cast<size_t>(i)];
      problem.SetParameterLowerBound(z.data(), i, g.lower / param_scale(i));
      problem.SetParameterUpperBound(z.data(), i, g.upper / param_scale(i));
    }
  }

  /// Levenberg–Marquardt crawls along an active bound: a parameter at its bound after a stage (or at
  /// the start of a warm fit) is held there for the rest of the fit; at_bound reports it and its sigma
  /// is not computed.
  void pin_parameters_at_bounds() {
    const std::vector<int> before = pinned;
    for (int i = 0; i < np; ++i) {
      const auto& g = model.parameters()[static_cast<size_t>(i)];
      const double lo = g.lower / param_scale(i), hi = g.upper / param_scale(i), tol = 1e-6 * std::max(1.0, std::abs(z(i)));
      if ((z(i) <= lo + tol || z(i) >= hi - tol) && std::find(pinned.begin(), pinned.end(), i) == pinned.end()) pinned.push_back(i);
    }
    if (pinned == before) return;
    std::sort(pinned.begin(), pinned.end());
    if (static_cast<int>(pinned.size()) == np) {
      problem.SetParameterBlockConstant(z.data());
    } else {
      problem.SetManifold(z.data(), new ceres::SubsetManifold(np, pinned));
    }
  }

  /// Continuation in the continuity weight: a small weight first (the segments follow their data, the
  /// parameters move freely: wide convergence), then larger ones from there, until the segments join
  /// into one trajectory and the estimate is the output-error one (at weight 1 alone the gaps absorb the
  /// rigid-body inertia and the payload slides along the EI2-payload valley). The iteration budget is
  /// the whole fit's; a stage before the last only has to bring the next near its optimum.
  void solve_stages(GreyBoxFit& out) {
    ceres::Solver::Options so = stage_options(opt);
    Progress progress;
    progress.report = &opt.on_iteration;
    progress.stop = opt.stop;
    if (opt.on_iteration || opt.stop) so.callbacks.push_back(&progress);
    int iterations = 0;
    for (size_t stage = 0; stage < opt.continuity_weights.size(); ++stage) {
      weight = opt.continuity_weights[stage];
      progress.stage = static_cast<int>(stage);
      const bool last = stage + 1 == opt.continuity_weights.size();
      so.function_tolerance = last ? 1e-10 : 1e-6;
      so.parameter_tolerance = last ? 1e-10 : 1e-6;
      so.max_num_iterations = std::max(1, opt.max_iterations - iterations);
      solvers::solve_silently(so, problem, out);
      iterations += out.iterations;
      if (!last) pin_parameters_at_bounds();
    }
    out.iterations = iterations;
    out.continuity_weight = weight;
    if (!pinned.empty()) {  // the Jacobian at the solution is of every parameter (the held ones' columns dropped there)
      problem.SetParameterBlockVariable(z.data());
      problem.SetManifold(z.data(), nullptr);
    }
  }

  /// The output residuals' sum of squares and the largest continuity gap (the last nx rows of every
  /// segment but the last), from the residuals at the solution.
  double output_sum_of_squares(const std::vector<double>& res, GreyBoxFit& out, int& rows) const {
    double ssr = 0.0;
    int at = 0;
    rows = 0;
    for (int s = 0; s < S; ++s) {
      const int m = output_rows(s);
      for (int i = 0; i < m; ++i) ssr += res[static_cast<size_t>(at + i)] * res[static_cast<size_t>(at + i)];
      rows += m;
      at += m;
      if (s + 1 < S) {
        for (int i = 0; i < nx; ++i) out.max_continuity_gap = std::max(out.max_continuity_gap, std::abs(res[static_cast<size_t>(at + i)]) / weight);
        at += nx;
      }
    }
    return ssr;
  }

  /// The estimate is that of one trajectory (the gaps are closed by the last weight): its covariance is
  /// that of the output error with the segments joined, the free quantities being z and the first
  /// state. The joined Jacobian follows from the multiple-shooting one J by the chain rule through the
  /// continuity blocks, x_{s+1} = Φ(x_s, z) with dΦ = (scale / w) (J^c_x dx_s + J^c_z dz):
  ///   D_0 = [0 I],  D_{s+1} = Φ_x D_s + [Φ_z 0],  rows of segment s: J^o_z [I 0] + J^o_x D_s.
  /// (The penalty's own Jacobian would count the gaps as measurements: its sigma shrinks with the weight.)
  /// Ceres orders J's columns by parameter block as added: z, then x_0, x_1, …
  Mat joined_jacobian(const Mat& J, int rows) const {
    const int nf = np + nx;
    Mat Jo(rows, nf), D = Mat::Zero(nx, nf), next(nx, nf);
    D.rightCols(nx).setIdentity();
    int r0 = 0, o0 = 0;
    for (int s = 0; s < S; ++s) {
      const int m = output_rows(s);
      const int xc = np + s * nx;
      Jo.middleRows(o0, m).noalias() = J.block(r0, xc, m, nx) * D;
      Jo.block(o0, 0, m, np) += J.block(r0, 0, m, np);
      o0 += m;
      r0 += m;
      if (s + 1 < S) {
        const Vec back = state_scale / weight;
        next.noalias() = back.asDiagonal() * J.block(r0, xc, nx, nx) * D;
        next.leftCols(np) += back.asDiagonal() * J.block(r0, 0, nx, np);
        D = next;
        r0 += nx;
      }
    }
    return Jo;
  }

  /// Covariance of the free parameters (those held at a bound dropped: no sigma for them), their
  /// correlation, and the two parameter combinations the data determine worst.
  void covariance(const Mat& Jo, GreyBoxFit& out) const {
    std::vector<int> free_p, cols;
    for (int i = 0; i < np; ++i)
      if (std::find(pinned.begin(), pinned.end(), i) == pinned.end()) free_p.push_back(i);
    for (const int i : free_p) cols.push_back(i);
    for (int i = 0; i < nx; ++i) cols.push_back(np + i);
    const int nfree = static_cast<int>(free_p.size()), nc = static_cast<int>(cols.size());
    const solvers::ScaledJacobian a = solvers::analyse_jacobian(Jo(Eigen::all, cols));
    const Vec& sv = a.singular;
    const Mat& V = a.V;
    out.scaled_condition = a.condition;
    // The smallest singular directions whose parameter part is not negligible.
    for (int k = nc - 1; k >= 0 && out.weak_directions.size() < 2 && nfree > 0; --k) {
      const Vec v = V.col(k);
      const double pn = v.head(nfree).norm();
      if (pn < 0.3) continue;
      std::string combo;
      for (int j = 0; j < nfree; ++j)
        if (std::abs(v(j)) >= 0.1 * pn)
          combo += fmt::format("{}{:+.2f} {}", combo.empty() ? "" : " ", v(j) / pn,
                               model.parameters()[static_cast<size_t>(free_p[static_cast<size_t>(j)])].key);
      out.weak_directions.push_back(fmt::format("{} (scaled singular value {:.3g} of {:.3g}{})", combo, sv(k), sv(0),
                                                sv(k) <= 1e-8 * sv(0) ? ": not identifiable from these data" : ""));
    }
    if (a.deficiency(1e-10) != 0) {
      out.covariance_note = fmt::format(
          "the Jacobian is rank deficient ({} of {} directions undetermined, column-scaled condition {:.3g}): no "
          "covariance", a.deficiency(1e-10), nc, out.scaled_condition);
      return;
    }
    const Mat cf = a.covariance(out.residual_sigma).topLeftCorner(nfree, nfree);
    Mat cov = Mat::Constant(np, np, std::nan(""));
    for (int j = 0; j < nfree; ++j)
      for (int k = 0; k < nfree; ++k) cov(free_p[static_cast<size_t>(j)], free_p[static_cast<size_t>(k)]) = cf(j, k);
    cov = param_scale.asDiagonal() * cov * param_scale.asDiagonal();  // z -> values
    out.sigma = cov.diagonal().cwiseSqrt();
    out.correlation = cov.array() / (out.sigma * out.sigma.transpose()).array();
    if (!pinned.empty()) {
      std::string held;
      for (const int i : pinned) held += (held.empty() ? "" : ", ") + model.parameters()[static_cast<size_t>(i)].key;
      out.covariance_note = fmt::format("{} held at a bound: no sigma (the others' are conditional on it)", held);
    }
  }

  /// Residual statistics, continuity, covariance and identifiability from the Jacobian at the solution.
  void analyse_solution(GreyBoxFit& out) {
    std::vector<double> res;
    ceres::CRSMatrix crs;
    ceres::Problem::EvaluateOptions eo;
    eo.num_threads = static_cast<int>(std::max(1u, opt.threads));
    if (!problem.Evaluate(eo, nullptr, &res, nullptr, &crs)) {
      out.covariance_note = "the Jacobian could not be evaluated at the solution: no covariance";
      return;
    }
    int rows = 0;
    const double ssr = output_sum_of_squares(res, out, rows);
    const int dof = rows - (np + nx);
    out.residual_sigma = dof > 0 ? std::sqrt(ssr / dof) : std::nan("");
    if (!opt.covariance || dof <= 0) return;
    Mat J = Mat::Zero(crs.num_rows, crs.num_cols);
    for (int r = 0; r < crs.num_rows; ++r)
      for (int k = crs.rows[static_cast<size_t>(r)]; k < crs.rows[static_cast<size_t>(r) + 1]; ++k)
        J(r, crs.cols[static_cast<size_t>(k)]) = crs.values[static_cast<size_t>(k)];
    covariance(joined_jacobian(J, rows), out);
  }
};

}  // namespace

GreyBoxFit fit_greybox(const GreyBoxModel& model, const GreyBoxData& data, const Vec& start,
                       const GreyBoxFitOptions& opt) {
  quiet();
  const auto t0 = std::chrono::steady_clock::now();
  const int np = model.np(), nx = model.nx();
  const auto N = static_cast<int>(data.y.rows());
  FLEXARM_CHECK(start.size() == np, "fit_greybox: start has the wrong size");
  FLEXARM_CHECK(data.u.rows() == N && data.u.cols() == 2, "fit_greybox: u must be N x 2");
  if (const std::string why = opt.invalid_reason(); !why.empty()) throw InputError(why);
  const int L = opt.segment_samples;
  if (N < L) throw InputError(fmt::format("the record has {} samples, fewer than one segment ({})", N, L));
  GreyBoxFit out;
  out.substeps = opt.substeps > 0 ? opt.substeps : greybox_substeps(model, data.dt);
  out.output_scale = output_scales(data.y);
  ShootingFit f(model, data, opt, segment_cuts(N, L));
  f.weight = opt.continuity_weights.front();
  f.state_scale = Vec::Ones(nx);
  f.param_scale.resize(np);
  f.z.resize(np);
  for (int i = 0; i < np; ++i) {
    f.param_scale(i) = model.parameters()[static_cast<size_t>(i)].scale;
    f.z(i) = start(i) / f.param_scale(i);
  }
  const bool warm = !opt.segment_states.empty();
  if (warm) {
    FLEXARM_CHECK(static_cast<int>(opt.segment_states.size()) == f.S, "fit_greybox: segment_states has the wrong size");
    out.segment_states = opt.segment_states;
  } else {
    out.segment_states.resize(static_cast<size_t>(f.S));
    for (int s = 0; s < f.S; ++s)
      out.segment_states[static_cast<size_t>(s)] = guess_greybox_state(model, data, f.cuts[static_cast<size_t>(s)]);
    f.fit_segment_states_alone(out);
  }
  // The spread over the segments' states, or the given one (the same objective as the fit the warm start comes from).
  if (opt.state_scale.size() != 0) {
    FLEXARM_CHECK(opt.state_scale.size() == nx, "fit_greybox: state_scale has the wrong size");
    f.state_scale = opt.state_scale;
  } else {
    f.state_scale = spread_state_scales(out.segment_states, model.nq());
  }
  out.state_scale = f.state_scale;
  f.build(out);
  if (warm) f.pin_parameters_at_bounds();
  f.solve_stages(out);
  out.values = f.z.cwiseProduct(f.param_scale);
  out.sigma = Vec::Constant(np, std::nan(""));
  f.analyse_solution(out);
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace flexarm
