// NLopt adapter (C API: the C++ wrapper turns an exception in the objective into a stop). The only
// file with NLopt headers.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>

#include <fmt/format.h>
#include <nlopt.h>

#include "flexarm/core/error.hpp"
#include "flexarm/tuning/optimizer.hpp"

namespace flexarm {
namespace {

struct Context {
  const Objective* f;
  const SearchSpace* space;
  const OptimizerSettings* s;
  OptimizeResult* out;
  const Vec* x0;               ///< the start, and
  std::vector<double> z0;      ///< its image in the unit cube: NLopt's first point is evaluated at x0 exactly
  nlopt_opt opt{nullptr};      ///< to stop the search
  std::exception_ptr abort;    ///< an OutputError from the objective: rethrown after NLopt returns
  bool budget_spent{false};    ///< stopped by the adapter at max_evaluations (the original DIRECT overshoots)
};

bool is_log(const SearchSpace& sp, Eigen::Index i) {
  return !sp.log_scale.empty() && sp.log_scale[static_cast<size_t>(i)];
}

Vec from_unit(const SearchSpace& sp, const double* z) {
  Vec x(sp.lower.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double zi = std::clamp(z[i], 0.0, 1.0);
    x(i) = is_log(sp, i) ? sp.lower(i) * std::pow(sp.upper(i) / sp.lower(i), zi)
                         : sp.lower(i) + zi * (sp.upper(i) - sp.lower(i));
  }
  return x;
}

double to_unit(const SearchSpace& sp, Eigen::Index i, double x) {
  if (sp.upper(i) == sp.lower(i)) return 0.0;
  return is_log(sp, i) ? std::log(x / sp.lower(i)) / std::log(sp.upper(i) / sp.lower(i))
                       : (x - sp.lower(i)) / (sp.upper(i) - sp.lower(i));
}

double evaluate(unsigned n, const double* z, double* grad, Context* c) {
  if (grad)
    for (unsigned i = 0; i < n; ++i) grad[i] = 0.0;  // derivative-free algorithms only (checked)
  if (c->out->evaluations >= c->s->max_evaluations) {  // NLopt's own count is checked per sweep by some
    c->budget_spent = true;
    nlopt_force_stop(c->opt);
    return HUGE_VAL;
  }
  EvaluationRecord e;
  e.index = c->out->evaluations++;
  e.x = std::equal(c->z0.begin(), c->z0.end(), z) ? *c->x0 : from_unit(*c->space, z);
  if (c->abort) return HUGE_VAL;  // stopping: NLopt may still call once
  try {
    e.value = (*c->f)(e.x);
    if (!std::isfinite(e.value)) {
      e.ok = false;
      e.reason = fmt::format("objective value {}", e.value);
    }
  } catch (const OutputError&) {
    // Not a failed evaluation: a result could not be written (the journal). Stop the search and let
    // the caller see the error; the exception does not cross NLopt's C frames.
    c->abort = std::current_exception();
    --c->out->evaluations;
    nlopt_force_stop(c->opt);
    return HUGE_VAL;
  } catch (const std::exception& ex) {
    e.ok = false;
    e.reason = ex.what();
  } catch (...) {
    e.ok = false;
    e.reason = "unknown exception";
  }
  if (!e.ok) {
    e.value = c->s->failure_value;
    ++c->out->failures;
  } else if (!c->out->found || e.value < c->out->best_value) {
    c->out->found = true;
    c->out->best_value = e.value;
    c->out->best_x = e.x;
  }
  const double v = e.value;
  c->out->history.push_back(std::move(e));
  return v;
}

/// NLopt's objective: no exception may cross its C frames. One that escapes evaluate() (from the
/// bookkeeping around the objective, e.g. an allocation) stops the search and reaches the caller.
double callback(unsigned n, const double* z, double* grad, void* data) noexcept {
  auto* c = static_cast<Context*>(data);
  try {
    return evaluate(n, z, grad, c);
  } catch (...) {
    if (!c->abort) c->abort = std::current_exception();
    nlopt_force_stop(c->opt);
    return HUGE_VAL;
  }
}

const char* result_name(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS: return "SUCCESS";
    case NLOPT_STOPVAL_REACHED: return "STOPVAL_REACHED";
    case NLOPT_FTOL_REACHED: return "FTOL_REACHED";
    case NLOPT_XTOL_REACHED: return "XTOL_REACHED";
    case NLOPT_MAXEVAL_REACHED: return "MAXEVAL_REACHED";
    case NLOPT_MAXTIME_REACHED: return "MAXTIME_REACHED";
    case NLOPT_FAILURE: return "FAILURE";
    case NLOPT_INVALID_ARGS: return "INVALID_ARGS";
    case NLOPT_OUT_OF_MEMORY: return "OUT_OF_MEMORY";
    case NLOPT_ROUNDOFF_LIMITED: return "ROUNDOFF_LIMITED";
    case NLOPT_FORCED_STOP: return "FORCED_STOP";
    default: return "UNKNOWN";
  }
}

bool is_mlsl(nlopt_algorithm a) {
  return a == NLOPT_G_MLSL || a == NLOPT_G_MLSL_LDS || a == NLOPT_GN_MLSL || a == NLOPT_GN_MLSL_LDS;
}

bool is_auglag(nlopt_algorithm a) {
  return a == NLOPT_AUGLAG || a == NLOPT_AUGLAG_EQ || a == NLOPT_LN_AUGLAG || a == NLOPT_LN_AUGLAG_EQ;
}

/// Does this NLopt build run `a`? One evaluation on a 2-variable box: a build without an algorithm's
/// optional part (Debian's 2.7 has GN_AGS's name but answers INVALID_ARGS at once, evaluating nothing)
/// is known before a search, not after it. Cached per algorithm.
bool runs_here(nlopt_algorithm a) {
  static std::mutex m;
  static std::map<int, bool> known;
  const std::lock_guard<std::mutex> lock(m);
  if (const auto it = known.find(static_cast<int>(a)); it != known.end()) return it->second;
  nlopt_opt o = nlopt_create(a, 2), local = nullptr;  // 2: NEWUOA needs n >= 2
  bool ok = o != nullptr;
  if (ok) {
    const double lo[2] = {0.0, 0.0}, hi[2] = {1.0, 1.0};
    nlopt_set_lower_bounds(o, lo);
    nlopt_set_upper_bounds(o, hi);
    nlopt_set_min_objective(o, [](unsigned, const double* x, double*, void*) { return x[0] * x[0] + x[1] * x[1]; },
                            nullptr);
    nlopt_set_maxeval(o, 1);
    if (is_mlsl(a)) {
      local = nlopt_create(NLOPT_LN_BOBYQA, 2);
      nlopt_set_local_optimizer(o, local);
    }
    double x[2] = {0.5, 0.5}, f = 0.0;
    ok = nlopt_optimize(o, x, &f) != NLOPT_INVALID_ARGS;
    nlopt_destroy(o);
    if (local) nlopt_destroy(local);
  }
  known[static_cast<int>(a)] = ok;
  return ok;
}

/// The algorithm of `name`, if the gain search can run it: derivative-free, and not a wrapper whose
/// only purpose is a constraint the search does not have.
nlopt_algorithm parse(const std::string& name, const char* key) {
  const nlopt_algorithm a = nlopt_algorithm_from_string(name.c_str());
  if (static_cast<int>(a) < 0 || a >= NLOPT_NUM_ALGORITHMS)
    throw InputError(fmt::format("{} '{}' is not an NLopt algorithm name (e.g. LN_BOBYQA, GN_DIRECT_L)", key, name));
  if (name.rfind("LD_", 0) == 0 || name.rfind("GD_", 0) == 0)
    throw InputError(fmt::format("{} '{}' needs gradients; the gain search is derivative-free (LN_*, GN_*, G_MLSL*)",
                                 key, name));
  if (is_auglag(a))
    throw InputError(fmt::format("{} '{}' is NLopt's augmented Lagrangian, a wrapper that turns nonlinear constraints "
                                 "into a sequence of bound-constrained searches; the gain search has bounds only (its "
                                 "constraints are penalties), so give the inner algorithm itself (e.g. LN_BOBYQA)",
                                 key, name));
  if (!runs_here(a)) {
    int major = 0, minor = 0, bugfix = 0;
    nlopt_version(&major, &minor, &bugfix);
    throw InputError(fmt::format("{} '{}': this NLopt build ({}.{}.{}) cannot run it (it returns INVALID_ARGS on "
                                 "any problem, evaluating nothing); choose another algorithm",
                                 key, name, major, minor, bugfix));
  }
  return a;
}

/// The local algorithm an MLSL search runs from each of its sample points: a local derivative-free one.
nlopt_algorithm parse_local(const std::string& name) {
  const nlopt_algorithm a = parse(name, "local_algorithm");
  if (name.rfind("LN_", 0) != 0)
    throw InputError(fmt::format("local_algorithm '{}' must be a local derivative-free algorithm (LN_*, e.g. "
                                 "LN_BOBYQA): MLSL runs it from each of its sample points",
                                 name));
  return a;
}

}  // namespace

std::vector<std::string> search_algorithm_names() {
  std::vector<std::string> out;
  for (int i = 0; i < NLOPT_NUM_ALGORITHMS; ++i) {
    const char* name = nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(i));
    if (name) out.emplace_back(name);
  }
  return out;
}

Status OptimizeResult::outcome() const {
  if (!found) return {"no_successful_evaluation", nlopt_result};
  for (const char* normal : {"SUCCESS", "STOPVAL_REACHED", "FTOL_REACHED", "XTOL_REACHED", "MAXEVAL_REACHED", "MAXTIME_REACHED"})
    if (nlopt_result == normal) return {"ok", nlopt_result};
  std::string code = "nlopt_" + nlopt_result;
  for (auto& c : code) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return {code, nlopt_result};
}

void validate_settings(const OptimizerSettings& s) {
  const nlopt_algorithm a = parse(s.algorithm, "algorithm");
  if (is_mlsl(a)) (void)parse_local(s.local_algorithm);
  if (s.max_evaluations < 1) throw InputError(fmt::format("max_evaluations must be >= 1, got {}", s.max_evaluations));
  if (!(s.max_time_s >= 0)) throw InputError(fmt::format("max_time_s must be >= 0, got {}", s.max_time_s));
  if (!(s.xtol_rel >= 0) || !(s.ftol_rel >= 0))
    throw InputError(fmt::format("xtol_rel and ftol_rel must be >= 0, got {} and {}", s.xtol_rel, s.ftol_rel));
  if (!(s.initial_step > 0 && s.initial_step <= 1))
    throw InputError(fmt::format("initial_step must be in (0, 1] (the unit cube), got {}", s.initial_step));
}

OptimizeResult minimize(const Objective& f, const Vec& x0, const SearchSpace& sp, const OptimizerSettings& s) {
  const auto start = std::chrono::steady_clock::now();
  const auto n = x0.size();
  if (n == 0) throw InputError("minimize: no variables");
  if (sp.lower.size() != n || sp.upper.size() != n ||
      (!sp.log_scale.empty() && static_cast<Eigen::Index>(sp.log_scale.size()) != n))
    throw InputError("minimize: bounds and initial point differ in size");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(std::isfinite(sp.lower(i)) && std::isfinite(sp.upper(i)) && sp.lower(i) < sp.upper(i)))
      throw InputError(fmt::format("variable {}: bounds [{}, {}] are empty or not finite", i, sp.lower(i), sp.upper(i)));
    if (is_log(sp, i) && !(sp.lower(i) > 0))
      throw InputError(fmt::format("variable {}: log scale needs lower > 0, got {}", i, sp.lower(i)));
    if (!(x0(i) >= sp.lower(i) && x0(i) <= sp.upper(i)))
      throw InputError(fmt::format("variable {}: initial value {} outside [{}, {}]", i, x0(i), sp.lower(i), sp.upper(i)));
  }
  validate_settings(s);
  const nlopt_algorithm alg = parse(s.algorithm, "algorithm");
  OptimizeResult out;
  Context ctx{&f, &sp, &s, &out, &x0, {}, nullptr, nullptr};
  nlopt_srand(static_cast<unsigned long>(s.seed));
  nlopt_opt o = nlopt_create(alg, static_cast<unsigned>(n));
  if (!o) throw InternalError(fmt::format("nlopt_create failed for {} in {} dimensions", s.algorithm, n));
  ctx.opt = o;
  nlopt_opt local = nullptr;
  std::vector<double> lo(static_cast<size_t>(n), 0.0), hi(static_cast<size_t>(n), 1.0), z(static_cast<size_t>(n)),
      step(static_cast<size_t>(n), s.initial_step);
  for (Eigen::Index i = 0; i < n; ++i) z[static_cast<size_t>(i)] = to_unit(sp, i, x0(i));
  ctx.z0 = z;
  nlopt_set_lower_bounds(o, lo.data());
  nlopt_set_upper_bounds(o, hi.data());
  nlopt_set_min_objective(o, callback, &ctx);
  nlopt_set_maxeval(o, s.max_evaluations);
  if (s.max_time_s > 0) nlopt_set_maxtime(o, s.max_time_s);
  if (s.xtol_rel > 0) nlopt_set_xtol_rel(o, s.xtol_rel);
  if (s.ftol_rel > 0) nlopt_set_ftol_rel(o, s.ftol_rel);
  nlopt_set_initial_step(o, step.data());
  if (is_mlsl(alg)) {
    local = nlopt_create(parse_local(s.local_algorithm), static_cast<unsigned>(n));
    if (!local) {
      nlopt_destroy(o);
      throw InternalError(fmt::format("nlopt_create failed for {} in {} dimensions", s.local_algorithm, n));
    }
    if (s.xtol_rel > 0) nlopt_set_xtol_rel(local, s.xtol_rel);
    if (s.ftol_rel > 0) nlopt_set_ftol_rel(local, s.ftol_rel);
    nlopt_set_initial_step(local, step.data());
    nlopt_set_local_optimizer(o, local);
  }
  double fz = 0.0;
  const nlopt_result r = nlopt_optimize(o, z.data(), &fz);
  out.nlopt_result = ctx.budget_spent && r == NLOPT_FORCED_STOP ? "MAXEVAL_REACHED" : result_name(r);
  nlopt_destroy(o);
  if (local) nlopt_destroy(local);
  if (ctx.abort) std::rethrow_exception(ctx.abort);
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace flexarm
