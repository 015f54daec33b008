#include "flexarm/tuning_job/tune_run.hpp"

#include <memory>

#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/versions.hpp"
#include "flexarm/schema/problem.hpp"

namespace flexarm {

TuneRun run_tune_in(const TuneJob& job, const std::filesystem::path& dir, const TuneRunInfo& info,
                    std::vector<JournalEntry> replay, bool plots,
                    const std::function<void(const TuneProgress&)>& on_evaluation) {
  namespace fs = std::filesystem;
  std::unique_ptr<JournalWriter> journal;
  if (!replay.empty()) journal = std::make_unique<JournalWriter>((dir / "journal.jsonl").string(), replay);
  TuneRunOptions opt;
  opt.threads = info.threads;
  opt.shard_index = info.shard_index;
  opt.shard_count = info.shard_count;
  opt.replay = std::move(replay);
  opt.on_evaluation = [&](const TuneProgress& p) {
    if (!journal) {  // the first evaluation is the (feasible) start point: create the run directory now
      try {
        fs::create_directories(dir);
        write_file_atomic(dir / "job.yaml", to_yaml(job));
        write_file_atomic(dir / "run.json", tune_run_json(info));
        write_file_atomic(dir / "versions.json", versions_json());
        write_file_atomic(dir / "problem.resolved.yaml", to_yaml(job.base));
        journal = std::make_unique<JournalWriter>((dir / "journal.jsonl").string(), std::vector<JournalEntry>{});
      } catch (...) {  // a run directory without its journal cannot be resumed: leave nothing
        std::error_code ec;
        fs::remove_all(dir, ec);
        throw;
      }
    }
    if (!p.entry->eval.replayed) journal->append(*p.entry);
    if (on_evaluation) on_evaluation(p);
  };
  TuneRun run;
  run.result = run_tune(job, opt);
  run.written = write_tune_results(dir, job, run.result, info, plots, info.threads);
  return run;
}

}  // namespace flexarm
