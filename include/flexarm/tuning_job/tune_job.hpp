#pragma once
/// @file A gain-tuning job (problems/tune/*.yaml, format in problems/README.md): the base problem, the
/// controller to tune, the decision variables by key path, the scenarios, the objective, the
/// constraints and the search. Everything is validated when the job is read, so a bad job stops
/// before any simulation.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_keys.hpp"
#include "flexarm/tuning/optimizer.hpp"

namespace flexarm {

/// A decision variable: a numeric key path of the problem (schema/problem_keys.hpp).
struct TuneVariable {
  std::string key;
  double lower{0.0}, upper{0.0}, initial{0.0};  ///< initial: the base problem's value unless given
  bool log{false};                              ///< searched in log(x) (needs lower > 0)
};

/// Sampled parameter uncertainty: every scenario is simulated at `samples` draws of the parameters
/// (the same draws in every scenario: common random numbers), seeded. `design_nominal`: the controller is
/// designed on the scenario's unperturbed plant (controller_model) and runs on the sampled one.
struct TuneUncertainty {
  struct Parameter {
    std::string key;
    enum class Kind { kUniform, kNormal } kind{Kind::kUniform};
    double lower{0.0}, upper{0.0};  ///< uniform: the range; normal: truncation (redrawn outside)
    double mean{0.0}, std{0.0};
  };
  std::vector<Parameter> parameters;
  int samples{0};  ///< 0: no uncertainty section
  std::uint64_t seed{1};
  bool design_nominal{true};
};

/// One scenario: the base problem with a partial problem merged over it (maps merge key by key, any
/// other value replaces) and then numeric values set by key path (a grid point's or a sample's values).
struct TuneScenario {
  std::string name;
  std::string overlay_yaml;  ///< the partial problem as given (flow YAML; "{}" if none)
  std::vector<std::pair<std::string, double>> set;
  Problem problem;  ///< the resolved scenario problem (before the variables are applied)
};

struct TuneObjective {
  std::vector<std::pair<std::string, double>> weights;  ///< term name → weight > 0 (run_terms.hpp)
  /// How the scenarios' objectives combine: mean | worst (the maximum) | cvar (the mean of the worst
  /// ⌈α S⌉ of the S scenarios: the conditional value at risk at level α; α = 1 is the mean, α → 0 the worst).
  enum class Aggregate { kMean, kWorst, kCvar } aggregate{Aggregate::kMean};
  double cvar_alpha{0.2};
  /// The aggregate of per-scenario objectives (all finite).
  double combine(std::vector<double> values) const;
  std::string aggregate_name() const;
  bool normalise{true};    ///< divide each term by its value at the start point in the same scenario
};

struct TuneConstraints {
  bool peak_torque{true}, joint_range{true}, stability{true};
  /// stability holds when the sampled loop's largest growth rate ln(ρ)/T [1/s] is ≤ this (default 0:
  /// asymptotically stable; a positive bound accepts modes that grow no faster, docs/TUNING.md).
  double max_growth_rate{0.0};
};

struct TuneJob {
  std::string source;  ///< the job file
  std::string name;
  std::uint64_t seed{1};
  Problem base;          ///< the problem the variables are applied to
  std::string controller;  ///< ct_pid | adaptive | rl | pd
  std::vector<TuneVariable> variables;
  std::vector<TuneScenario> scenarios;  ///< grid points and uncertainty samples expanded
  TuneUncertainty uncertainty;          ///< as given (its draws are in the scenarios' set values)
  TuneObjective objective;
  TuneConstraints constraints;
  OptimizerSettings search;  ///< max_evaluations is per start; the seed of start s is seed + s
  int starts{1};             ///< start 0 at the initial values, the others uniform in the (log-)box
  bool compare{true};        ///< simulate the base problem with the start and the best values at the end

  std::vector<std::string> variable_names() const;
  Vec initial_point() const;
  SearchSpace space() const;
  /// The variables' key/value pairs at x.
  std::vector<std::pair<std::string, double>> assignment(const Vec& x) const;
};

/// What the command line changes in a job before it is resolved (tune --problem, --set, budgets).
struct TuneJobOverrides {
  std::string problem;                ///< replaces the job's `problem:` (a file; empty: the job's)
  std::vector<ProblemSetting> set;    ///< applied to the base problem before variables and scenarios
  int max_evaluations{0};             ///< > 0: replaces search.max_evaluations
  double max_time_s{-1.0};            ///< >= 0: replaces search.max_time_s (0: no limit)
  bool any() const { return !problem.empty() || !set.empty() || max_evaluations > 0 || max_time_s >= 0; }
};

/// @throws InputError naming the file, line, key and value of the first problem found.
TuneJob load_tune_job(const std::string& path, const TuneJobOverrides& overrides = {});
/// The same from YAML text; a `problem:` given as a file name is read relative to `base_dir`.
TuneJob load_tune_job_text(const std::string& text, const std::string& source, const std::string& base_dir,
                           const TuneJobOverrides& overrides = {});

/// The job with its problem inlined and every default filled in; load_tune_job reads it back to the
/// same job (the run directory's job.yaml, from which --resume and merge rebuild the job).
std::string to_yaml(const TuneJob& job);

}  // namespace flexarm
