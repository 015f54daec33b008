#include "flexarm/learning/learners.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/learning/policy_iteration.hpp"
#include "flexarm/learning/q_critic.hpp"
#include "flexarm/learning/quadratic_critic.hpp"

namespace flexarm {

const char* to_string(LearnStatus s) {
  static constexpr const char* kNames[] = {"converged", "max_iterations", "failed"};
  return kNames[static_cast<int>(s)];
}

const char* to_string(LearnAlgorithm a) {
  switch (a) {
    case LearnAlgorithm::kActorCritic: return "actor-critic";
    case LearnAlgorithm::kLsPi: return "ls-pi";
    case LearnAlgorithm::kRlsPi: return "rls-pi";
    case LearnAlgorithm::kQLearning: return "q-learning";
    case LearnAlgorithm::kIrl: return "irl";
    case LearnAlgorithm::kOffPolicy: return "off-policy";
  }
  return "?";
}

std::vector<LearnAlgorithm> all_learn_algorithms() {
  return {LearnAlgorithm::kOffPolicy, LearnAlgorithm::kIrl,   LearnAlgorithm::kQLearning,
          LearnAlgorithm::kLsPi,      LearnAlgorithm::kRlsPi, LearnAlgorithm::kActorCritic};
}

std::optional<LearnAlgorithm> parse_learn_algorithm(const std::string& s) {
  for (auto a : all_learn_algorithms())
    if (s == to_string(a)) return a;
  return std::nullopt;
}

bool learns_continuous_time(LearnAlgorithm a) {
  return a == LearnAlgorithm::kIrl || a == LearnAlgorithm::kOffPolicy;
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Iteration bookkeeping shared by the learners: records an iterate and decides whether to stop.
class Tracer {
 public:
  explicit Tracer(LearnAlgorithm a, const LearnSettings& s) : s_(s), t0_(Clock::now()) { trace_.algorithm = a; }
  /// Records (P_l, K_l); returns true when the learner should stop (converged or out of iterations).
  bool record(const Mat& P, const Mat& K, const Mat& K_prev, long samples, const Regression& reg, int unknowns) {
    LearnIterate it;
    it.iteration = static_cast<int>(trace_.iterates.size()) + 1;
    it.P = P;
    it.K = K;
    it.samples = samples;
    it.rank = reg.rank;
    it.unknowns = unknowns;
    it.condition = reg.condition;
    it.seconds = seconds_since(t0_);
    trace_.iterates.push_back(it);
    trace_.samples = samples;
    if ((K - K_prev).norm() <= s_.tol * K.norm()) return finish(LearnStatus::kConverged, "");
    if (it.iteration >= s_.max_iterations) return finish(LearnStatus::kMaxIterations, "");
    return false;
  }
  /// One policy iteration's outcome: the value P of the gain evaluated, the improved gain Kn, the
  /// regression (rank, condition), the samples used so far; why, when the step failed.
  struct Step {
    Mat P, Kn;
    Regression reg;
    long samples{0};
    std::string why;
    bool fail(std::string reason, long used) {
      why = std::move(reason);
      samples = used;
      return false;
    }
  };
  /// The skeleton every learner shares: from K, step(K, out) evaluates and improves, until the gain
  /// stops changing, the iterations are used, or a step fails (a refusal with its reason).
  template <class F>
  LearnTrace iterate(Mat K, int unknowns, F&& step) {
    Step out;
    for (;;) {
      if (!step(K, out)) return refuse(out.why, out.samples);
      if (record(out.P, out.Kn, K, out.samples, out.reg, unknowns)) break;
      K = out.Kn;
    }
    return take();
  }
  /// Stops with a refusal (the last accepted iterate stays).
  LearnTrace refuse(const std::string& why, long samples) {
    trace_.samples = samples;
    finish(LearnStatus::kFailed, fmt::format("iteration {}: {}", trace_.iterates.size() + 1, why));
    return take();
  }
  LearnTrace take() {
    trace_.seconds = seconds_since(t0_);
    return std::move(trace_);
  }

 private:
  bool finish(LearnStatus status, std::string message) {
    trace_.status = status;
    trace_.message = std::move(message);
    return true;
  }
  const LearnSettings& s_;
  Clock::time_point t0_;
  LearnTrace trace_;
};

/// Positive semi-definite up to round-off (the value of a stabilising policy with Q >= 0, R > 0).
bool positive_semidefinite(const Mat& P) {
  const Vec ev = Eigen::SelfAdjointEigenSolver<Mat>(P).eigenvalues();
  return ev.minCoeff() >= -1e-9 * std::max(1.0, ev.cwiseAbs().maxCoeff());
}

bool positive_definite(const Mat& P) {
  const Vec ev = Eigen::SelfAdjointEigenSolver<Mat>(P).eigenvalues();
  return ev.minCoeff() > 1e-12 * std::max(1.0, ev.cwiseAbs().maxCoeff());
}

int default_samples(const LearnSettings& s, int unknowns) { return s.samples > 0 ? s.samples : 2 * unknowns; }

/// One on-policy window of discrete-time data under u = -K x + e.
struct Window {
  Mat X, Xn, U;  ///< columns x_k, x_{k+1}, u_k
  Mat Xc;        ///< corrected transitions x_{k+1} - B e_k
};

bool collect_window(LinearPlant& plant, const Mat& B, const Mat& K, int N, Vec& x, Window& w, std::string& why,
                    const LearnSettings& s) {
  const int n = plant.n(), m = plant.m();
  w.X.resize(n, N);
  w.Xn.resize(n, N);
  w.U.resize(m, N);
  w.Xc.resize(n, N);
  for (int k = 0; k < N; ++k) {
    if (s.resets) x = plant.random_state(s.reset_scale);
    const Vec e = plant.next_exploration();
    const Vec u = -K * x + e;
    const Vec xn = plant.step(x, u);
    if (!xn.allFinite() || xn.norm() > 1e150) {
      why = "the state diverged";
      return false;
    }
    w.X.col(k) = x;
    w.U.col(k) = u;
    w.Xn.col(k) = xn;
    w.Xc.col(k) = xn - B * e;
    x = xn;
  }
  return true;
}

/// Hewer's improvement with B^T P A from the data: B^T P (x_{k+1} - B u_k) = B^T P A x_k.
bool improve_from_data(const Window& w, const Mat& B, const Mat& P, const Mat& Rd, double gamma, Mat& K,
                       std::string& why) {
  const Mat target = (B.transpose() * P * (w.Xn - B * w.U)).transpose();  // N x m
  Eigen::ColPivHouseholderQR<Mat> qr(w.X.transpose());
  if (qr.rank() < w.X.rows()) {
    why = "the states of the window do not span the state space (cannot form B^T P A)";
    return false;
  }
  const Mat BtPA = qr.solve(target).transpose();
  const Mat S = Rd + gamma * B.transpose() * P * B;
  K = S.ldlt().solve(gamma * BtPA);
  return true;
}

}  // namespace

LearnTrace learn_least_squares_pi(LinearPlant& plant, const Mat& B, const Mat& Qd, const Mat& Rd, double gamma,
                                  const Mat& K0, const Vec& x0, const LearnSettings& s, bool recursive) {
  FLEXARM_CHECK(!plant.continuous(), "ls-pi learns a discrete-time problem");
  Tracer tr(recursive ? LearnAlgorithm::kRlsPi : LearnAlgorithm::kLsPi, s);
  const int n = plant.n(), nb = quadratic_basis_size(n);
  const int N = std::max(default_samples(s, nb), n);
  Vec x = x0;
  long samples = 0;
  Vec a(nb), b(nb);
  std::string why;
  return tr.iterate(K0, nb, [&](const Mat& K, Tracer::Step& out) {
    Window w;
    if (!collect_window(plant, B, K, N, x, w, why, s)) return out.fail(why, samples);
    samples += N;
    const Mat Qk = Qd + K.transpose() * Rd * K;
    Mat Phi(N, nb);
    Vec y(N);
    for (int k = 0; k < N; ++k) {
      quadratic_basis(w.X.col(k), a);
      quadratic_basis(w.Xc.col(k), b);
      Phi.row(k) = (a - gamma * b).transpose();
      y(k) = w.X.col(k).dot(Qk * w.X.col(k));
    }
    Regression reg;
    if (!recursive) {
      reg = solve_regression(Phi, y, s.rank_tol);
    } else {
      // Recursive least squares, started exactly from the batch solution of the first nb rows (no
      // prior covariance, hence no regularisation bias), then one rank-one update per sample.
      reg = solve_regression(Phi.topRows(nb), y.head(nb), s.rank_tol);
      if (reg.ok) {
        const Mat Ph = Phi.topRows(nb);
        Mat Pc = (Ph.transpose() * Ph).inverse();
        Vec W = reg.w;
        for (int k = nb; k < N; ++k) {
          const Vec phi = Phi.row(k).transpose();
          const Vec g = Pc * phi / (1.0 + phi.dot(Pc * phi));
          W += g * (y(k) - phi.dot(W));
          Pc -= g * (phi.transpose() * Pc);
        }
        reg.w = W;
      }
    }
    if (!reg.ok) return out.fail(reg.reason, samples);
    out.P = weights_to_matrix(reg.w, n);
    if (!positive_semidefinite(out.P)) return out.fail("the critic is not positive semi-definite", samples);
    if (!improve_from_data(w, B, out.P, Rd, gamma, out.Kn, why)) return out.fail(why, samples);
    out.reg = reg;
    out.samples = samples;
    return true;
  });
}

LearnTrace learn_actor_critic(LinearPlant& plant, const Mat& B, const Mat& Qd, const Mat& Rd, double gamma,
                              const Mat& K0, const Vec& x0, const LearnSettings& s) {
  FLEXARM_CHECK(!plant.continuous(), "actor-critic learns a discrete-time problem");
  Tracer tr(LearnAlgorithm::kActorCritic, s);
  const int n = plant.n(), nb = quadratic_basis_size(n);
  const int block = 10 * nb;
  Vec x = x0;
  long samples = 0;
  GradientCritic critic(n, s.gradient_gain, Vec::Zero(nb));
  std::string why;
  return tr.iterate(K0, nb, [&](const Mat& K, Tracer::Step& out) {
    const Mat Qk = Qd + K.transpose() * Rd * K;
    // Policy evaluation by the gradient rule until W settles (or the sample budget is spent); the last
    // block of data also gives B^T P A for the improvement.
    long used = 0;
    Window w;
    for (;;) {
      const Vec W_start = critic.weights();
      if (!collect_window(plant, B, K, block, x, w, why, s)) return out.fail(why, samples + used);
      for (int k = 0; k < block; ++k) {
        const Vec xk = w.X.col(k);
        critic.update(xk, w.Xc.col(k), xk.dot(Qk * xk), gamma);
      }
      used += block;
      if (!critic.weights().allFinite())
        return out.fail(fmt::format("the gradient critic diverged (Gamma = {} too large for this data)",
                                    s.gradient_gain),
                        samples + used);
      if ((critic.weights() - W_start).norm() <= s.gradient_tol * critic.weights().norm()) break;
      if (used >= s.gradient_max_samples) break;
    }
    samples += used;
    out.P = weights_to_matrix(critic.weights(), n);
    if (!positive_semidefinite(out.P)) return out.fail("the critic is not positive semi-definite", samples);
    if (!improve_from_data(w, B, out.P, Rd, gamma, out.Kn, why)) return out.fail(why, samples);
    out.reg = Regression{};  // no regression: rank and condition are not defined for the gradient rule
    out.samples = samples;
    return true;
  });
}

namespace {

/// One Q-learning policy evaluation of K on the batch and its improvement. Returns false (with why)
/// when the regression is refused or H_uu is not positive definite. The regressors: q_td_rows.
bool q_iteration(const Mat& X, const Mat& U, const Mat& Xn, const Mat& Qd, const Mat& Rd, double gamma, const Mat& K,
                 const LearnSettings& s, Mat& P, Mat& Kn, Regression& reg, std::string& why,
                 const QInstruments* iv = nullptr) {
  const auto n = X.rows(), m = U.rows(), nz = n + m, N = X.cols();
  const Mat Phi = q_td_rows(X, U, Xn, gamma, K);
  Vec y(N);
  for (Eigen::Index k = 0; k < N; ++k) y(k) = X.col(k).dot(Qd * X.col(k)) + U.col(k).dot(Rd * U.col(k));
  if (iv) {
    // Instrumental variables: the same rows built from noise-free instrument data, Psi^T Phi w = Psi^T y.
    const Mat Psi = q_td_rows(iv->X, iv->U, iv->Xn, gamma, K);
    reg = solve_regression(Psi.transpose() * Phi, Psi.transpose() * y, s.rank_tol);
  } else {
    reg = solve_regression(Phi, y, s.rank_tol);
  }
  if (!reg.ok) {
    why = reg.reason;
    return false;
  }
  const Mat H = weights_to_matrix(reg.w, static_cast<int>(nz));
  const Mat Huu = H.bottomRightCorner(m, m);
  if (!positive_definite(Huu)) {
    why = "H_uu of the Q-function is not positive definite";
    return false;
  }
  Kn = Huu.ldlt().solve(H.bottomLeftCorner(m, n));
  Mat T(nz, n);
  T << Mat::Identity(n, n), -K;
  P = T.transpose() * H * T;  // the value of the evaluated policy K
  P = 0.5 * (P + P.transpose());
  return true;
}

}  // namespace

LearnTrace learn_q_batch(const Mat& X, const Mat& U, const Mat& Xn, const Mat& Qd, const Mat& Rd, double gamma,
                         const Mat& K0, const LearnSettings& s, const QInstruments* instruments) {
  Tracer tr(LearnAlgorithm::kQLearning, s);
  const int nb = quadratic_basis_size(static_cast<int>(X.rows() + U.rows()));
  const long samples = X.cols();
  if (instruments)
    FLEXARM_CHECK(instruments->X.cols() == X.cols() && instruments->X.rows() == X.rows() &&
                      instruments->U.rows() == U.rows(),
                  "learn_q_batch: instruments of another shape than the data");
  return tr.iterate(K0, nb, [&](const Mat& K, Tracer::Step& out) {
    out.samples = samples;
    return q_iteration(X, U, Xn, Qd, Rd, gamma, K, s, out.P, out.Kn, out.reg, out.why, instruments);
  });
}

namespace {
constexpr double kMaxBatchCondition = 1e7;
}  // namespace

LearnTrace learn_q(LinearPlant& plant, const Mat& Qd, const Mat& Rd, double gamma, const Mat& K0, const Vec& x0,
                   const LearnSettings& s) {
  FLEXARM_CHECK(!plant.continuous(), "q-learning learns a discrete-time problem");
  const int n = plant.n(), m = plant.m(), nb = quadratic_basis_size(n + m);
  const int N = default_samples(s, nb);
  Vec x = x0;
  long samples = 0;
  Mat X, U, Xn;
  // Appends `count` samples under the behaviour gain Kb (keep: what the batch holds already).
  auto collect = [&](const Mat& Kb, long keep, long count) {
    X.conservativeResize(n, keep + count);
    U.conservativeResize(m, keep + count);
    Xn.conservativeResize(n, keep + count);
    for (long k = keep; k < keep + count; ++k) {
      if (s.resets) x = plant.random_state(s.reset_scale);
      const Vec u = -Kb * x + plant.next_exploration();
      const Vec xn = plant.step(x, u);
      if (!xn.allFinite() || xn.norm() > 1e150) return false;
      X.col(k) = x;
      U.col(k) = u;
      Xn.col(k) = xn;
      x = xn;
    }
    samples += count;
    return true;
  };
  Tracer tr(LearnAlgorithm::kQLearning, s);
  if (s.reuse_data) {
    if (!collect(K0, 0, N)) return tr.refuse("the state diverged", samples);
    // With the sample count left to the learner: the batch doubles (up to 16x the unknowns) while its
    // first regression's condition puts the weights' rounding floor (condition x eps) above 1e-9.
    while (s.samples == 0 && X.cols() < 16L * nb) {
      Mat P, Kn;
      Regression reg;
      std::string why;
      if (!q_iteration(X, U, Xn, Qd, Rd, gamma, K0, s, P, Kn, reg, why) || reg.condition <= kMaxBatchCondition) break;
      if (!collect(K0, X.cols(), X.cols())) return tr.refuse("the state diverged", samples);
    }
    return learn_q_batch(X, U, Xn, Qd, Rd, gamma, K0, s);
  }
  // Online (Bradtke et al.): fresh data under the current policy and probing for every evaluation.
  return tr.iterate(K0, nb, [&](const Mat& K, Tracer::Step& out) {
    if (!collect(K, 0, N)) return out.fail("the state diverged", samples);
    out.samples = samples;
    return q_iteration(X, U, Xn, Qd, Rd, gamma, K, s, out.P, out.Kn, out.reg, out.why);
  });
}

LearnTrace learn_irl(LinearPlant& plant, const Mat& B, const Mat& Q, const Mat& R, const Mat& K0,
                     const LearnSettings& s) {
  FLEXARM_CHECK(plant.continuous(), "irl learns a continuous-time problem");
  Tracer tr(LearnAlgorithm::kIrl, s);
  const int n = plant.n(), nb = quadratic_basis_size(n);
  const int N = default_samples(s, nb);
  long samples = 0;
  Vec a(nb), b(nb);
  const auto Rf = R.ldlt();
  return tr.iterate(K0, nb, [&](const Mat& K, Tracer::Step& out) {
    const Mat Qk = Q + K.transpose() * R * K;
    Mat Phi(N, nb);
    Vec y(N);
    for (int k = 0; k < N; ++k) {
      const IntervalData d = plant.interval_without_exploration(plant.random_state(s.reset_scale), K, s.interval);
      if (!d.ok()) return out.fail(d.error, samples);
      quadratic_basis(d.x0, a);
      quadratic_basis(d.x1, b);
      Phi.row(k) = (a - b).transpose();
      y(k) = (Qk.cwiseProduct(d.Ixx)).sum();
    }
    samples += N;
    out.reg = solve_regression(Phi, y, s.rank_tol);
    if (!out.reg.ok) return out.fail(out.reg.reason, samples);
    out.P = weights_to_matrix(out.reg.w, n);
    if (!positive_semidefinite(out.P)) return out.fail("the critic is not positive semi-definite", samples);
    out.Kn = Rf.solve(B.transpose() * out.P);
    out.samples = samples;
    return true;
  });
}

LearnTrace learn_off_policy(LinearPlant& plant, const Mat& Q, const Mat& R, const Mat& K0, const Vec& x0,
                            const LearnSettings& s) {
  FLEXARM_CHECK(plant.continuous(), "off-policy learns a continuous-time problem");
  Tracer tr(LearnAlgorithm::kOffPolicy, s);
  const int n = plant.n(), m = plant.m(), nb = quadratic_basis_size(n), unknowns = nb + m * n;
  const int N = default_samples(s, unknowns);
  // One batch under the exploratory behaviour u = -K0 x + e, reused by every iteration.
  std::vector<IntervalData> data;
  data.reserve(static_cast<size_t>(N));
  Vec x = x0;
  for (int k = 0; k < N; ++k) {
    if (s.resets) x = plant.random_state(s.reset_scale);
    IntervalData d = plant.interval(x, K0, s.interval);
    if (!d.ok()) return tr.refuse(d.error, k);
    x = d.x_end;
    data.push_back(std::move(d));
  }
  const long samples = N;
  Mat Phi(N, unknowns);
  Vec y(N), a(nb), b(nb);
  for (int k = 0; k < N; ++k) {
    quadratic_basis(data[static_cast<size_t>(k)].x1, a);
    quadratic_basis(data[static_cast<size_t>(k)].x0, b);
    Phi.row(k).head(nb) = (a - b).transpose();
  }
  return tr.iterate(K0, unknowns, [&](const Mat& K, Tracer::Step& out) {
    const Mat Qk = Q + K.transpose() * R * K;
    for (int k = 0; k < N; ++k) {
      const IntervalData& d = data[static_cast<size_t>(k)];
      const Mat CR = (d.Ixu + d.Ixx * K.transpose()) * R;  // int x (u + K x)^T R, n x m
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < n; ++j) Phi(k, nb + i * n + j) = -2.0 * CR(j, i);
      y(k) = -(Qk.cwiseProduct(d.Ixx)).sum();
    }
    out.reg = solve_regression(Phi, y, s.rank_tol);
    if (!out.reg.ok) return out.fail(out.reg.reason, samples);
    out.P = weights_to_matrix(out.reg.w.head(nb), n);
    if (!positive_semidefinite(out.P)) return out.fail("the critic is not positive semi-definite", samples);
    out.Kn.resize(m, n);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < n; ++j) out.Kn(i, j) = out.reg.w(nb + i * n + j);
    out.samples = samples;
    return true;
  });
}

}  // namespace flexarm
