// Learning problems (learning_job/learn_problem.hpp): refused with an InputError or read.
#include "flexarm/learning_job/learn_problem.hpp"

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace flexarm;
  fuzz::refused_or_read([&] { (void)load_learn_problem(fuzz::as_file(fuzz::text_of(data, size), "learn.yaml")); });
  return 0;
}
