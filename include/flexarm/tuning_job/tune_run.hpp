#pragma once
/// @file A tuning run in its directory: the search (tune_search.hpp) with every evaluation journaled, the
/// directory created with job.yaml, run.json, versions.json and the resolved problem once the start
/// point is evaluated (a job that fails before leaves nothing), and the result files at the end
/// (tune_output.hpp). With a replay (the journal of an interrupted run) it continues that run.
#include <filesystem>
#include <functional>
#include <vector>

#include "flexarm/tuning_job/tune_journal.hpp"
#include "flexarm/tuning_job/tune_output.hpp"
#include "flexarm/tuning_job/tune_search.hpp"

namespace flexarm {

struct TuneRun {
  TuneResult result;
  TuneWritten written;
};

/// `on_evaluation` sees each evaluation after it is journaled (an exception from it stops the search;
/// the journal keeps what was done, so the run can be resumed).
TuneRun run_tune_in(const TuneJob& job, const std::filesystem::path& dir, const TuneRunInfo& info,
                    std::vector<JournalEntry> replay, bool plots,
                    const std::function<void(const TuneProgress&)>& on_evaluation = {});

}  // namespace flexarm
