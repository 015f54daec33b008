// Logs (identify) and torque profiles (simulate --torque) (io/csv.hpp): each reader refuses with an
// InputError or reads; a log that is read has finite cells, and its time column a sample time or a
// refusal.
#include "flexarm/io/csv.hpp"

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace flexarm;
  const std::string path = fuzz::as_file(fuzz::text_of(data, size), "log.csv");
  fuzz::refused_or_read([&] { (void)read_csv_header(path); });
  fuzz::refused_or_read([&] {
    const Mat m = read_csv_columns(path, {"t", "tau1"});
    if (!m.allFinite()) fuzz::violated("a log read with a non-finite cell");
    (void)uniform_sample_time(path, m.col(0));
  });
  fuzz::refused_or_read([&] { (void)read_torque_profile(path); });
  return 0;
}
