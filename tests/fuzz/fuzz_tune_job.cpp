// Tuning jobs (tuning/tune_job.hpp): refused with an InputError or read; a job that is read writes the
// job.yaml that --resume and merge read back.
#include "flexarm/tuning_job/tune_job.hpp"

#include "fuzz_support.hpp"

#ifndef FLEXARM_SOURCE_DIR
#error "FLEXARM_SOURCE_DIR: the source tree (problems/ for a job's problem file)"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace flexarm;
  const std::string base = std::string(FLEXARM_SOURCE_DIR) + "/problems/tune";
  fuzz::refused_or_read([&] {
    const TuneJob job = load_tune_job_text(fuzz::text_of(data, size), "fuzz.yaml", base);
    const std::string written = to_yaml(job);
    try {
      (void)load_tune_job_text(written, "job.yaml", base);
    } catch (const InputError& e) {
      fuzz::violated(std::string("a job's job.yaml does not reload: ") + e.what() + "\n" + written);
    }
  });
  return 0;
}
