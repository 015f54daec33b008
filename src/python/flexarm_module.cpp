// flexarm._flexarm: the job layer from Python (docs/PYTHON.md). Plain structs and Eigen in, numpy and
// dicts out; every long call runs with the GIL released in a worker thread while this thread watches
// for Ctrl-C; bad input is flexarm.InputError (a ValueError) with the library's message.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <fstream>
#include <set>
#include <mutex>
#include <optional>
#include <thread>

#include <pybind11/complex.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include "flexarm/analysis/frf.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/identification/greybox_job.hpp"
#include "flexarm/identification_job/identify_output.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/io/output_lock.hpp"
#include "flexarm/learning_job/learn_output.hpp"
#include "flexarm/learning_job/learn_problem.hpp"
#include "flexarm/learning_job/learn_run.hpp"
#include "flexarm/linearize_job/linearize_output.hpp"
#include "flexarm/riccati/riccati.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_keys.hpp"
#include "flexarm/schema/run_output.hpp"
#include "flexarm/simulation_job/simulate_job.hpp"
#include "flexarm/tuning_job/tune_job.hpp"
#include "flexarm/tuning_job/tune_run.hpp"

namespace py = pybind11;
using namespace flexarm;

namespace {

/// Thrown from a progress callback once Ctrl-C was seen: stops the search where it can be stopped.
struct Interrupted : std::exception {
  const char* what() const noexcept override { return "interrupted"; }
};

/// Worker threads kept for reuse: a thread's first LAPACK call costs ~0.2 ms of OpenBLAS buffer setup,
/// which a fresh thread per call would pay every time. A worker is taken idle or created, and goes back
/// to the idle list after its task. The pool is never destroyed (its threads are detached and blocked
/// on their own condition variable at interpreter exit).
class WorkerPool {
 public:
  static WorkerPool& instance() {
    static WorkerPool* pool = new WorkerPool();  // never freed: no destructor races a blocked worker
    return *pool;
  }
  /// Runs `task` on an idle worker and returns at once; `task` must not throw.
  void post(std::function<void()> task) {
    Worker* w = nullptr;
    {
      std::lock_guard<std::mutex> lock(m_);
      if (!idle_.empty()) {
        w = idle_.back();
        idle_.pop_back();
      }
    }
    if (!w) {
      w = new Worker();
      std::thread([this, w] { loop(w); }).detach();
    }
    std::lock_guard<std::mutex> lock(w->m);
    w->task = std::move(task);
    w->cv.notify_one();
  }

 private:
  struct Worker {
    std::mutex m;
    std::condition_variable cv;
    std::function<void()> task;
  };
  void loop(Worker* w) {
    for (;;) {
      std::function<void()> task;
      {
        std::unique_lock<std::mutex> lock(w->m);
        w->cv.wait(lock, [&] { return static_cast<bool>(w->task); });
        task = std::move(w->task);
        w->task = nullptr;
      }
      task();
      std::lock_guard<std::mutex> lock(m_);
      idle_.push_back(w);
    }
  }
  std::mutex m_;
  std::vector<Worker*> idle_;
};

/// Runs `f` on a worker thread with the GIL released; this thread checks for signals every 20 ms and,
/// on Ctrl-C, sets `stop` (which the computation reads), waits for the worker and raises
/// KeyboardInterrupt. Nothing half-written stays behind: the jobs write through staged folders and
/// atomic files.
template <class F>
auto run_interruptibly(F&& f, std::atomic<bool>& stop) -> decltype(f()) {
  using R = decltype(f());
  std::optional<R> out;
  std::exception_ptr error;
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    WorkerPool::instance().post([&] {
      try {
        out.emplace(f());
      } catch (...) {
        error = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m);
      done = true;
      cv.notify_one();
    });
    std::unique_lock<std::mutex> lock(m);
    while (!cv.wait_for(lock, std::chrono::milliseconds(20), [&] { return done; })) {
      if (interrupted) continue;
      lock.unlock();
      {
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) interrupted = true;  // KeyboardInterrupt is now the pending error
      }
      if (interrupted) stop = true;
      lock.lock();
    }
  }
  if (interrupted) throw py::error_already_set();
  if (error) {
    try {
      std::rethrow_exception(error);
    } catch (const Interrupted&) {
      throw py::error_already_set();
    }
  }
  return std::move(*out);
}

/// A short call (milliseconds at most: nothing for Ctrl-C to stop): on this thread with the GIL released,
/// without the worker hand-off; a Ctrl-C that came meanwhile is raised when it returns.
template <class F>
auto run_released(F&& f) -> decltype(f()) {
  std::optional<decltype(f())> out;
  {
    py::gil_scoped_release release;
    out.emplace(f());
  }
  if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  return std::move(*out);
}

// ---- arrays ----

Mat matrix_arg(const py::handle& obj, const char* name) {
  const auto a = py::array_t<double, py::array::forcecast>::ensure(obj);
  if (!a) throw InputError(fmt::format("argument {}: expected a 2-D array of numbers", name));
  if (a.ndim() != 2)
    throw InputError(fmt::format("argument {}: expected a 2-D array, got {} dimension(s)", name, a.ndim()));
  Mat M(a.shape(0), a.shape(1));
  const auto v = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (py::ssize_t k = 0; k < a.shape(1); ++k) M(i, k) = v(i, k);
  return M;
}

Vec vector_arg(const py::handle& obj, const char* name) {
  const auto a = py::array_t<double, py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1) throw InputError(fmt::format("argument {}: expected a 1-D array of numbers", name));
  Vec v(a.shape(0));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) v(i) = a.at(i);
  return v;
}

py::array_t<double> to_numpy(const Mat& M) {
  py::array_t<double> a({M.rows(), M.cols()});
  auto v = a.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index k = 0; k < M.cols(); ++k) v(i, k) = M(i, k);
  return a;
}

py::array_t<double> table_numpy(const Table& t) {
  py::array_t<double> a({static_cast<py::ssize_t>(t.rows.size()), static_cast<py::ssize_t>(t.columns.size())});
  auto v = a.mutable_unchecked<2>();
  for (size_t i = 0; i < t.rows.size(); ++i)
    for (size_t k = 0; k < t.columns.size(); ++k) v(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(k)) = t.rows[i][k];
  return a;
}

py::array_t<std::complex<double>> complex_numpy(const std::vector<std::complex<double>>& z) {
  py::array_t<std::complex<double>> a(static_cast<py::ssize_t>(z.size()));
  for (size_t i = 0; i < z.size(); ++i) a.mutable_at(static_cast<py::ssize_t>(i)) = z[i];
  return a;
}

py::object json_object(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

// ---- problems ----

/// The settings of `set` (key path -> value): a str as YAML text, anything else as its JSON text.
std::vector<ProblemSetting> settings_arg(const py::object& set) {
  std::vector<ProblemSetting> out;
  if (set.is_none()) return out;
  if (!py::isinstance<py::dict>(set)) throw InputError("argument set: expected a dict of key path -> value");
  const py::object dumps = py::module_::import("json").attr("dumps");
  for (const auto& [k, v] : set.cast<py::dict>()) {
    if (!py::isinstance<py::str>(k)) throw InputError("argument set: keys are key paths (str), e.g. 'plant.payload.mass'");
    const std::string text = py::isinstance<py::str>(v) ? v.cast<std::string>() : dumps(v).cast<std::string>();
    out.push_back({k.cast<std::string>(), text});
  }
  return out;
}

Problem load_problem_py(const std::string& path, const py::object& set) {
  return with_problem_settings(load_problem(path), settings_arg(set));
}

Problem problem_arg(const py::object& p) {
  if (py::isinstance<Problem>(p)) return p.cast<Problem>();
  if (py::isinstance<py::str>(p) || py::isinstance(p, py::module_::import("os").attr("PathLike")))
    return load_problem(py::str(p).cast<std::string>());
  throw InputError("argument problem: expected a flexarm.Problem or the path of a problem file");
}

// ---- results ----

struct SimulationPy {
  std::string status, message, controller;
  std::vector<std::string> columns;
  py::array_t<double> data;
  py::object metrics, summary;
};

struct LinearPy {
  std::string status, message;
  py::array_t<double> A, B, C, D, Ad, Bd, Cd, Dd;
  double T{0};
  py::array_t<std::complex<double>> poles, poles_sampled;
  std::vector<std::string> states, inputs, outputs;
  double spectral_radius{NAN};
  py::object summary;
};

struct RiccatiPy {
  std::string status, message, method;
  py::array_t<double> X, K;
  double residual_rel{NAN}, forward_error_estimate{NAN}, condition{NAN}, time_s{NAN};
  bool stabilizing{false};
  py::array_t<std::complex<double>> closed_loop_eigenvalues;
};

struct FrfPy {
  py::array_t<double> frequency_hz, coherence, relative_error;
  py::array_t<std::complex<double>> H;
  long segment{0}, segments{0};
  double dt{NAN};
};

struct LearnedPy {
  std::string status, message;
  py::object K, P;
  double rel_err_K{NAN}, rel_err_P{NAN};
  long samples{0};
};

struct LearnPy {
  std::string status;
  std::map<std::string, LearnedPy> algorithms;
  std::vector<std::string> notes;
  py::object summary;
};

struct IdentifyPy {
  std::string status, message;
  std::map<std::string, double> values, sigma, fit_percent;
  std::string identified_yaml;  ///< the problem with the estimates of an accepted fit (status ok); else empty
  std::string candidate_yaml;   ///< the same for a fit that failed its checks (for inspection); else empty
  py::object summary;
};

struct TunePy {
  std::string status, out;
  std::map<std::string, double> best;
  double value{NAN};
  py::object summary;
};

// ---- the calls ----

TorqueRows torque_arg(const py::object& torque) {
  if (py::isinstance<py::str>(torque)) return read_torque_profile(torque.cast<std::string>());
  if (!py::isinstance<py::tuple>(torque) || py::len(torque) != 2)
    throw InputError("argument torque: expected a CSV path or a (t, tau) pair of arrays (t: N, tau: N x 2)");
  const py::tuple pair = torque.cast<py::tuple>();
  const Vec t = vector_arg(pair[0], "torque[0] (t)");
  const Mat tau = matrix_arg(pair[1], "torque[1] (tau)");
  if (tau.rows() != t.size() || tau.cols() != 2)
    throw InputError(fmt::format("argument torque: tau must be {} x 2 (one row per time), got {} x {}", t.size(),
                                 tau.rows(), tau.cols()));
  TorqueRows rows;
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t(i)) || !tau.row(i).allFinite())
      throw InputError(fmt::format("argument torque: row {} is not finite", i));
    if (i == 0 && t(i) < 0) throw InputError(fmt::format("argument torque: starts at t = {}, before 0", t(i)));
    if (i > 0 && !(t(i) > t(i - 1)))
      throw InputError(fmt::format("argument torque: times must increase strictly, got {} after {}", t(i), t(i - 1)));
    rows.times.push_back(t(i));
    rows.torques.emplace_back(tau(i, 0), tau(i, 1));
  }
  if (rows.times.empty()) throw InputError("argument torque: no rows");
  return rows;
}

SimulationPy simulate_py(const py::object& problem, const py::object& controller, const py::object& torque,
                         const py::object& t_end, const py::object& seed, const py::object& q0) {
  const Problem p = problem_arg(problem);
  SimulateOptions o;
  if (!controller.is_none()) o.controllers = {controller.cast<std::string>()};
  if (!torque.is_none()) o.torque = torque_arg(torque);
  if (!t_end.is_none()) o.t_end = t_end.cast<double>();
  if (!seed.is_none()) o.seed = seed.cast<std::uint64_t>();
  if (!q0.is_none()) o.q0 = q0.cast<std::vector<double>>();
  std::atomic<bool> stop{false};
  o.stop = &stop;
  const SimulateReport rep = run_interruptibly([&] { return run_simulations(p, o); }, stop);
  const ControllerRun& run = rep.runs.front();
  SimulationPy r;
  r.status = to_string(run.result.status);
  r.message = run.result.message;
  r.controller = run.name;
  r.columns = run.result.log.columns;
  r.data = table_numpy(run.result.log);
  r.summary = json_object(summary_json(rep.problem, rep.runs, rep.wall_time_s));
  r.metrics = r.summary["controllers"][py::str(run.name)]["metrics"];
  return r;
}

LinearPy linearize_py(const py::object& problem, const py::object& q, const py::object& outputs,
                      const py::object& controller, int points) {
  const Problem p = problem_arg(problem);
  LinearizeOptions o;
  if (!q.is_none()) o.q = q.cast<std::vector<double>>();
  if (!outputs.is_none()) o.outputs = outputs.cast<std::vector<std::string>>();
  if (!controller.is_none()) o.controller = controller.cast<std::string>();
  o.points = points;
  std::atomic<bool> stop{false};
  const LinearizeReport rep = run_interruptibly([&] { return linearize_problem(p, o); }, stop);
  LinearPy r;
  r.status = to_string(rep.status);
  r.message = rep.message;
  r.A = to_numpy(rep.continuous.A);
  r.B = to_numpy(rep.continuous.B);
  r.C = to_numpy(rep.continuous.C);
  r.D = to_numpy(rep.continuous.D);
  r.Ad = to_numpy(rep.sampled.A);
  r.Bd = to_numpy(rep.sampled.B);
  r.Cd = to_numpy(rep.sampled.C);
  r.Dd = to_numpy(rep.sampled.D);
  r.T = rep.T;
  std::vector<std::complex<double>> pc, pd;
  for (const Root& x : rep.poles) pc.push_back(x.value);
  for (const Root& x : rep.poles_sampled) pd.push_back(x.value);
  r.poles = complex_numpy(pc);
  r.poles_sampled = complex_numpy(pd);
  r.states = rep.continuous.states;
  r.inputs = rep.continuous.inputs;
  r.outputs = rep.continuous.outputs;
  r.spectral_radius = rep.spectral_radius;
  r.summary = json_object(linearize_summary(p, rep).dump());
  return r;
}

RiccatiPy riccati_py(const py::object& A, const py::object& B, const py::object& Q, const py::object& R,
                     const py::object& S, const std::string& time_domain, const std::string& method, double discount) {
  RiccatiProblem prob;
  if (time_domain == "continuous") {
    prob.domain = TimeDomain::kContinuous;
  } else if (time_domain == "discrete") {
    prob.domain = TimeDomain::kDiscrete;
  } else {
    throw InputError(fmt::format("argument time_domain: expected 'continuous' or 'discrete', got '{}'", printable(time_domain)));
  }
  prob.A = matrix_arg(A, "A");
  prob.B = matrix_arg(B, "B");
  prob.Q = matrix_arg(Q, "Q");
  prob.R = matrix_arg(R, "R");
  if (!S.is_none()) prob.S = matrix_arg(S, "S");
  if (!std::isfinite(discount) || discount < 0)
    throw InputError(fmt::format("argument discount: must be a finite number >= 0, got {}", discount));
  if (prob.domain == TimeDomain::kContinuous) {
    prob.discount_rate = discount;
  } else if (discount > 0) {
    if (discount > 1) throw InputError(fmt::format("argument discount: a discrete factor is in (0, 1], got {}", discount));
    prob.discount = discount;
  }
  if (const std::string why = invalid_riccati_problem(prob); !why.empty()) throw InputError(why);
  RiccatiOptions opt;
  const auto m = parse_riccati_method(method);
  if (!m) throw InputError(fmt::format("argument method: expected auto, schur, qz, newton, ipopt-p or ipopt-gain, got '{}'",
                                       printable(method)));
  opt.method = *m;
  // The direct methods and Newton take milliseconds on the problems a caller solves by hand; Ipopt may
  // take its CPU budget (30 s), so it runs where Ctrl-C is watched.
  const bool ipopt = opt.method == RiccatiMethod::kIpoptP || opt.method == RiccatiMethod::kIpoptGain;
  std::atomic<bool> stop{false};
  const RiccatiResult res = ipopt ? run_interruptibly([&] { return solve_riccati(prob, opt); }, stop)
                                  : run_released([&] { return solve_riccati(prob, opt); });
  RiccatiPy r;
  r.status = to_string(res.status);
  r.message = res.message;
  r.method = method_label(res);
  r.X = to_numpy(res.X);
  r.K = to_numpy(res.K);
  r.residual_rel = res.residual_rel;
  r.forward_error_estimate = res.forward_error;
  r.condition = res.condition;
  r.time_s = res.time_s;
  r.stabilizing = res.stabilizing;
  r.closed_loop_eigenvalues = complex_numpy(res.closed_loop_eigenvalues);
  return r;
}

/// flexarm.frf: the numerical core (analysis/frf.hpp) on arrays: u samples x nu, y samples x ny.
FrfPy frf_py(const py::object& u, const py::object& y, double dt, const std::string& method, const std::string& window,
             long segment, double overlap) {
  FrfOptions o;
  if (!parse_frf_method(method, o.method))
    throw InputError(fmt::format("argument method: expected 'welch' or 'etfe', got '{}'", printable(method)));
  if (!parse_frf_window(window, o.window))
    throw InputError(fmt::format("argument window: expected 'hann' or 'rectangular', got '{}'", printable(window)));
  o.segment = segment;
  o.overlap = overlap;
  Mat U = matrix_arg(u, "u"), Y = matrix_arg(y, "y");
  if (U.cols() > U.rows()) U.transposeInPlace();  // a row per input given: samples along the rows
  if (Y.cols() > Y.rows()) Y.transposeInPlace();
  const FrfEstimate e = run_released([&] { return estimate_frf(U, Y, dt, o); });
  FrfPy r;
  const auto nf = static_cast<py::ssize_t>(e.frequency_hz.size()), ny = static_cast<py::ssize_t>(Y.cols()),
             nu = static_cast<py::ssize_t>(U.cols());
  r.frequency_hz = py::array_t<double>(nf);
  r.H = py::array_t<std::complex<double>>({nf, ny, nu});
  r.relative_error = py::array_t<double>({nf, ny, nu});
  r.coherence = to_numpy(e.coherence);
  auto f = r.frequency_hz.mutable_unchecked<1>();
  auto h = r.H.mutable_unchecked<3>();
  auto eps = r.relative_error.mutable_unchecked<3>();
  for (py::ssize_t k = 0; k < nf; ++k) {
    f(k) = e.frequency_hz[static_cast<size_t>(k)];
    for (py::ssize_t i = 0; i < ny; ++i)
      for (py::ssize_t j = 0; j < nu; ++j) {
        h(k, i, j) = e.H[static_cast<size_t>(k)](i, j);
        eps(k, i, j) = e.relative_error[static_cast<size_t>(k)](i, j);
      }
  }
  r.segment = e.segment;
  r.segments = e.segments;
  r.dt = e.dt;
  return r;
}

/// A learning problem from a dict: A, B, Q, R (required), time_domain, K0, x0, sample_time, discount, name.
LearnProblem learn_problem_dict(const py::dict& d) {
  for (const auto& [k, v] : d) {
    static const std::set<std::string> known = {"A", "B", "Q", "R", "time_domain", "K0", "x0", "sample_time",
                                                "discount", "name", "seed"};
    if (!known.count(k.cast<std::string>()))
      throw InputError(fmt::format("learning problem: unknown key '{}' (known: A, B, Q, R, time_domain, K0, x0, "
                                   "sample_time, discount, name, seed)",
                                   printable(k.cast<std::string>())));
  }
  for (const char* k : {"A", "B", "Q", "R"})
    if (!d.contains(k)) throw InputError(fmt::format("learning problem: key '{}' is missing", k));
  LearnProblem lp;
  const std::string domain = d.contains("time_domain") ? d["time_domain"].cast<std::string>() : "continuous";
  if (domain != "continuous" && domain != "discrete")
    throw InputError(fmt::format("learning problem: time_domain must be continuous or discrete, got '{}'", printable(domain)));
  lp.plant.domain = domain == "continuous" ? TimeDomain::kContinuous : TimeDomain::kDiscrete;
  lp.plant.A = matrix_arg(d["A"], "A");
  lp.plant.B = matrix_arg(d["B"], "B");
  lp.plant.Q = matrix_arg(d["Q"], "Q");
  lp.plant.R = matrix_arg(d["R"], "R");
  if (d.contains("K0")) lp.K0 = matrix_arg(d["K0"], "K0");
  if (d.contains("x0")) lp.x0 = vector_arg(d["x0"], "x0");
  if (d.contains("sample_time")) lp.sample_time = d["sample_time"].cast<double>();
  if (d.contains("name")) lp.name = d["name"].cast<std::string>();
  if (d.contains("seed")) lp.seed = d["seed"].cast<std::uint64_t>();
  if (d.contains("discount")) {
    const double g = d["discount"].cast<double>();
    if (lp.plant.domain == TimeDomain::kContinuous) lp.plant.discount_rate = g;
    else lp.plant.discount = g;
  }
  if (const std::string why = invalid_riccati_problem(lp.plant); !why.empty()) throw InputError("learning problem: " + why);
  return lp;
}

LearnPy learn_py(const py::object& problem, const py::object& algorithm, const py::object& seed) {
  LearnProblem lp = py::isinstance<py::dict>(problem) ? learn_problem_dict(problem.cast<py::dict>())
                                                      : load_learn_problem(py::str(problem).cast<std::string>());
  const std::string alg = algorithm.is_none() ? std::string() : algorithm.cast<std::string>();
  const std::optional<std::uint64_t> s = seed.is_none() ? std::nullopt : std::optional<std::uint64_t>(seed.cast<std::uint64_t>());
  std::atomic<bool> stop{false};
  const auto t0 = std::chrono::steady_clock::now();
  const LearnJob job = run_interruptibly([&] { return run_learn_problem(lp, alg, s, &stop); }, stop);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  LearnPy r;
  r.status = job.status().code;
  for (const LearnReport& rep : job.reports) {
    LearnedPy a;
    a.status = rep.status().code;
    a.message = rep.verdict;
    if (!rep.trace.iterates.empty()) {
      a.K = to_numpy(rep.trace.iterates.back().K);
      a.P = to_numpy(rep.trace.iterates.back().P);
      a.samples = rep.trace.iterates.back().samples;
    } else {
      a.K = a.P = py::none();
    }
    a.rel_err_K = rep.rel_err_K;
    a.rel_err_P = rep.rel_err_P;
    r.algorithms[to_string(rep.algorithm)] = a;
  }
  r.notes = job.notes;
  r.summary = json_object(learn_summary(lp, job, wall).dump());
  return r;
}

/// The record of `log` (a CSV path or a dict of arrays with t, tau1, tau2 and the outputs).
void record_arg(const py::object& log, const py::object& outputs_arg, GreyBoxJob& job) {
  std::vector<std::string> outputs;
  if (!outputs_arg.is_none()) outputs = outputs_arg.cast<std::vector<std::string>>();
  auto default_outputs = [&](const std::vector<std::string>& names) {
    if (!outputs.empty()) return;
    for (const char* o : {"theta1", "theta2", "tip_defl1", "tip_defl2"})
      if (std::find(names.begin(), names.end(), o) != names.end()) outputs.push_back(o);
    if (outputs.empty()) throw InputError("argument log: none of theta1, theta2, tip_defl1, tip_defl2 is a column: give outputs");
  };
  Vec t;
  if (py::isinstance<py::dict>(log)) {
    const py::dict d = log.cast<py::dict>();
    std::vector<std::string> names;
    for (const auto& [k, v] : d) names.push_back(k.cast<std::string>());
    default_outputs(names);
    for (const std::string& c : std::vector<std::string>{"t", "tau1", "tau2"})
      if (!d.contains(c)) throw InputError(fmt::format("argument log: column '{}' is missing", c));
    t = vector_arg(d["t"], "log['t']");
    job.u.resize(t.size(), 2);
    job.y.resize(t.size(), static_cast<Eigen::Index>(outputs.size()));
    auto column = [&](const std::string& c) {
      if (!d.contains(c)) throw InputError(fmt::format("argument log: column '{}' is missing", printable(c)));
      const Vec v = vector_arg(d[py::str(c)], "a log column");
      if (v.size() != t.size())
        throw InputError(fmt::format("argument log: column '{}' has {} values, t has {}", printable(c), v.size(), t.size()));
      if (!v.allFinite()) throw InputError(fmt::format("argument log: column '{}' is not finite", printable(c)));
      return v;
    };
    job.u.col(0) = column("tau1");
    job.u.col(1) = column("tau2");
    for (size_t k = 0; k < outputs.size(); ++k) job.y.col(static_cast<Eigen::Index>(k)) = column(outputs[k]);
    job.dt = uniform_sample_time("log", t);
  } else {
    const std::string path = py::str(log).cast<std::string>();
    default_outputs(read_csv_header(path));
    std::vector<std::string> names = {"t", "tau1", "tau2"};
    names.insert(names.end(), outputs.begin(), outputs.end());
    const Mat M = read_csv_columns(path, names);
    t = M.col(0);
    job.u = M.middleCols(1, 2);
    job.y = M.rightCols(static_cast<Eigen::Index>(outputs.size()));
    job.dt = uniform_sample_time(path, t);
  }
  job.outputs = outputs;
}

IdentifyPy identify_py(const py::object& log, const py::object& problem_obj, const std::vector<std::string>& estimate,
                       const py::object& set, const py::object& starts, const py::object& outputs, double split,
                       std::uint64_t seed) {
  Problem problem = problem_arg(problem_obj);
  problem = with_problem_settings(problem, settings_arg(set));
  GreyBoxJob job;
  job.plant = problem.plant;
  job.keys = estimate;
  record_arg(log, outputs, job);
  job.split = split;
  if (!starts.is_none()) job.starts = starts.cast<int>();
  job.seed = seed;
  job.threads = std::max(1u, std::thread::hardware_concurrency());
  std::atomic<bool> stop{false};
  job.stop = &stop;
  const GreyBoxReport rep = run_interruptibly([&] { return run_greybox_identification(job); }, stop);
  IdentifyPy r;
  r.status = to_string(rep.status);
  r.message = rep.message;
  for (size_t i = 0; i < job.keys.size(); ++i) {
    r.values[job.keys[i]] = rep.fit.values.size() ? rep.fit.values(static_cast<Eigen::Index>(i)) : NAN;
    r.sigma[job.keys[i]] = rep.fit.sigma.size() ? rep.fit.sigma(static_cast<Eigen::Index>(i)) : NAN;
  }
  for (size_t k = 0; k < job.outputs.size(); ++k)
    r.fit_percent[job.outputs[k]] =
        rep.fit_validation.size() ? rep.fit_validation(static_cast<Eigen::Index>(k)) : NAN;
  if (rep.fit.values.size()) (rep.ok() ? r.identified_yaml : r.candidate_yaml) = to_yaml(identified_problem(problem, job, rep));
  r.summary = json_object(greybox_summary(problem, job, rep, "(python)").dump());
  return r;
}

TunePy tune_py(const std::string& job_path, const py::object& problem, const py::object& set,
               const py::object& max_evaluations, const py::object& out, unsigned threads, bool plots) {
  TuneJobOverrides over;
  if (!problem.is_none()) over.problem = py::str(problem).cast<std::string>();
  over.set = settings_arg(set);
  if (!max_evaluations.is_none()) {
    const int n = max_evaluations.cast<int>();
    if (n < 1) throw InputError(fmt::format("argument max_evaluations: must be >= 1, got {}", n));
    over.max_evaluations = n;
  }
  const TuneJob job = load_tune_job(job_path, over);
  namespace fs = std::filesystem;
  fs::path dir = out.is_none() ? new_run_path("results", job.name) : output_path(py::str(out).cast<std::string>(), "out");
  if (fs::exists(dir) && (!fs::is_directory(dir) || !fs::is_empty(dir)))
    throw InputError(fmt::format("argument out: {} exists and is not an empty folder", dir.string()));
  const OutputLock lock(dir);
  TuneRunInfo info;
  info.threads = threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  std::atomic<bool> stop{false};
  const TuneRun run = run_interruptibly(
      [&] {
        return run_tune_in(job, dir, info, {}, plots, [&](const TuneProgress&) {
          if (stop) throw Interrupted();
        });
      },
      stop);
  TunePy r;
  r.status = to_string(run.result.status);
  r.out = dir.string();
  for (size_t i = 0; i < job.variables.size(); ++i)
    r.best[job.variables[i].key] = run.result.best.x(static_cast<Eigen::Index>(i));
  r.value = run.result.best.value;
  std::ifstream in(dir / "summary.json");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  r.summary = json_object(text);
  return r;
}

}  // namespace

PYBIND11_MODULE(_flexarm, m) {
  m.doc() = "flexarm: design and validation of two-link flexible manipulator control (docs/PYTHON.md)";
  m.attr("__version__") = FLEXARM_VERSION;
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const InternalError& e) {
      PyErr_SetString(PyExc_RuntimeError, (std::string("flexarm internal error (a bug): ") + e.what()).c_str());
    }
  });

  py::class_<Problem>(m, "Problem", "A problem file, read and validated (flexarm.load_problem)")
      .def_readonly("name", &Problem::name)
      .def_readonly("source", &Problem::source)
      .def_readonly("seed", &Problem::seed)
      .def_property_readonly("controllers", [](const Problem& p) { return p.controllers.defined(); })
      .def_property_readonly("run_controllers", [](const Problem& p) { return p.controllers.run; })
      .def("resolved_yaml", [](const Problem& p) { return to_yaml(p); }, "The problem as `problem.resolved.yaml` holds it")
      .def("__repr__", [](const Problem& p) { return fmt::format("<flexarm.Problem '{}' from {}>", p.name, p.source); });

  py::class_<SimulationPy>(m, "Simulation")
      .def_readonly("status", &SimulationPy::status)
      .def_readonly("message", &SimulationPy::message)
      .def_readonly("controller", &SimulationPy::controller)
      .def_readonly("columns", &SimulationPy::columns)
      .def_readonly("data", &SimulationPy::data)
      .def_readonly("metrics", &SimulationPy::metrics)
      .def_readonly("summary", &SimulationPy::summary)
      .def("__getitem__", [](const SimulationPy& s, const std::string& c) {
        const auto it = std::find(s.columns.begin(), s.columns.end(), c);
        if (it == s.columns.end())
          throw py::key_error(fmt::format("'{}' is not a column (columns: {})", c, fmt::join(s.columns, ", ")));
        const py::ssize_t k = it - s.columns.begin();
        return py::array_t<double>(s.data[py::make_tuple(py::slice(py::none(), py::none(), py::none()), k)]);
      });

  py::class_<LinearPy>(m, "LinearModel")
      .def_readonly("status", &LinearPy::status).def_readonly("message", &LinearPy::message)
      .def_readonly("A", &LinearPy::A).def_readonly("B", &LinearPy::B).def_readonly("C", &LinearPy::C)
      .def_readonly("D", &LinearPy::D).def_readonly("Ad", &LinearPy::Ad).def_readonly("Bd", &LinearPy::Bd)
      .def_readonly("Cd", &LinearPy::Cd).def_readonly("Dd", &LinearPy::Dd).def_readonly("T", &LinearPy::T)
      .def_readonly("poles", &LinearPy::poles).def_readonly("poles_sampled", &LinearPy::poles_sampled)
      .def_readonly("states", &LinearPy::states).def_readonly("inputs", &LinearPy::inputs)
      .def_readonly("outputs", &LinearPy::outputs).def_readonly("spectral_radius", &LinearPy::spectral_radius)
      .def_readonly("summary", &LinearPy::summary);

  py::class_<RiccatiPy>(m, "RiccatiSolution")
      .def_readonly("status", &RiccatiPy::status).def_readonly("message", &RiccatiPy::message)
      .def_readonly("method", &RiccatiPy::method).def_readonly("X", &RiccatiPy::X).def_readonly("K", &RiccatiPy::K)
      .def_readonly("residual_rel", &RiccatiPy::residual_rel)
      .def_readonly("forward_error_estimate", &RiccatiPy::forward_error_estimate)
      .def_readonly("condition", &RiccatiPy::condition).def_readonly("stabilizing", &RiccatiPy::stabilizing)
      .def_readonly("time_s", &RiccatiPy::time_s)
      .def_readonly("closed_loop_eigenvalues", &RiccatiPy::closed_loop_eigenvalues);

  py::class_<LearnedPy>(m, "LearnedGain")
      .def_readonly("status", &LearnedPy::status).def_readonly("message", &LearnedPy::message)
      .def_readonly("K", &LearnedPy::K).def_readonly("P", &LearnedPy::P)
      .def_readonly("rel_err_K", &LearnedPy::rel_err_K).def_readonly("rel_err_P", &LearnedPy::rel_err_P)
      .def_readonly("samples", &LearnedPy::samples);
  py::class_<LearnPy>(m, "Learning")
      .def_readonly("status", &LearnPy::status).def_readonly("algorithms", &LearnPy::algorithms)
      .def_readonly("notes", &LearnPy::notes).def_readonly("summary", &LearnPy::summary);

  py::class_<IdentifyPy>(m, "Identification")
      .def_readonly("status", &IdentifyPy::status).def_readonly("message", &IdentifyPy::message)
      .def_readonly("values", &IdentifyPy::values).def_readonly("sigma", &IdentifyPy::sigma)
      .def_readonly("fit_percent", &IdentifyPy::fit_percent)
      .def_readonly("identified_yaml", &IdentifyPy::identified_yaml).def_readonly("candidate_yaml", &IdentifyPy::candidate_yaml)
      .def_readonly("summary", &IdentifyPy::summary);

  py::class_<TunePy>(m, "Tuning")
      .def_readonly("status", &TunePy::status).def_readonly("best", &TunePy::best).def_readonly("value", &TunePy::value)
      .def_readonly("out", &TunePy::out).def_readonly("summary", &TunePy::summary);

  m.def("load_problem", &load_problem_py, py::arg("path"), py::arg("set") = py::none(),
        "Reads and validates a problem file; `set` maps key paths to values, as --set");
  m.def("simulate", &simulate_py, py::arg("problem"), py::arg("controller") = py::none(), py::arg("torque") = py::none(),
        py::arg("t_end") = py::none(), py::arg("seed") = py::none(), py::arg("q0") = py::none(),
        "Simulates one controller of the problem (or the torque profile open loop)");
  m.def("linearize", &linearize_py, py::arg("problem"), py::arg("q") = py::none(), py::arg("outputs") = py::none(),
        py::arg("controller") = py::none(), py::arg("points") = 400, "The arm's linear model at q and its analysis");
  m.def("riccati", &riccati_py, py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"), py::arg("S") = py::none(),
        py::arg("time_domain") = "continuous", py::arg("method") = "auto", py::arg("discount") = 0.0,
        "The stabilising solution of the CARE / DARE and its gain u = -K x");
  m.def("learn", &learn_py, py::arg("problem"), py::arg("algorithm") = py::none(), py::arg("seed") = py::none(),
        "Policy iteration from data, each learner checked against the Riccati solution");
  py::class_<FrfPy>(m, "FrequencyResponse")
      .def_readonly("frequency_hz", &FrfPy::frequency_hz).def_readonly("H", &FrfPy::H)
      .def_readonly("coherence", &FrfPy::coherence).def_readonly("relative_error", &FrfPy::relative_error)
      .def_readonly("segment", &FrfPy::segment).def_readonly("segments", &FrfPy::segments).def_readonly("dt", &FrfPy::dt);
  m.def("frf", &frf_py, py::arg("u"), py::arg("y"), py::arg("dt"), py::arg("method") = "welch", py::arg("window") = "hann",
        py::arg("segment") = 0, py::arg("overlap") = 0.5,
        "The frequency response from data (Welch H1 or ETFE): .frequency_hz, .H[f, output, input] (NaN where an input "
        "does not excite f), .coherence[f, output], .relative_error[f, output, input] (docs/ANALYSIS.md)");
  m.def("identify", &identify_py, py::arg("log"), py::arg("problem"), py::arg("estimate"), py::arg("set") = py::none(),
        py::arg("starts") = py::none(), py::arg("outputs") = py::none(), py::arg("split") = 0.5, py::arg("seed") = 1,
        "Grey-box identification of the named plant parameters from a record");
  m.def("tune", &tune_py, py::arg("job"), py::arg("problem") = py::none(), py::arg("set") = py::none(),
        py::arg("max_evaluations") = py::none(), py::arg("out") = py::none(), py::arg("threads") = 0,
        py::arg("plots") = false, "A tuning job; its run directory is `out` (default results/<name>-...)");
}
