// --set KEY=VALUE (schema/problem_keys.hpp) on the paper's problem: refused with an InputError or applied;
// the changed problem's resolved YAML reloads.
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_keys.hpp"

#include "fuzz_support.hpp"

#ifndef FLEXARM_SOURCE_DIR
#error "FLEXARM_SOURCE_DIR: the source tree (problems/paper.yaml)"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace flexarm;
  static const Problem paper = load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml");
  fuzz::refused_or_read([&] {
    const Problem p = with_problem_settings(paper, {parse_problem_setting(fuzz::text_of(data, size))});
    try {
      (void)load_problem_text(to_yaml(p), "resolved.yaml");
    } catch (const InputError& e) {
      fuzz::violated(std::string("a --set problem's resolved YAML does not reload: ") + e.what());
    }
  });
  return 0;
}
