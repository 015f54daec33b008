#pragma once
/// @file The learn job on a learning problem: the learners it names on the linear plant it defines, or
/// q-learning on data recorded from the TLFM (its joint error dynamics, or its modal state through the
/// sensors) or read from a CSV log, each iterate checked against the Riccati solution.
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>

#include "flexarm/learning/learn_job.hpp"

namespace flexarm {

/// `algorithm`: a learner's name, "all" (every learner of the plant's time domain, and the discrete
/// ones on the sampled plant), or empty (the problem's); `seed` replaces the problem's; `stop` ends a
/// TLFM record's simulation early once set (a caller's Ctrl-C; the record is then short, said in a note).
/// @throws OptionError (algorithm) or InputError for a problem that cannot run.
LearnJob run_learn_problem(LearnProblem problem, const std::string& algorithm = {},
                           std::optional<std::uint64_t> seed = std::nullopt,
                           const std::atomic<bool>* stop = nullptr);

}  // namespace flexarm
