// Problem files (schema/problem.hpp): refused with an InputError or read; a problem that is read writes a
// resolved YAML (to_yaml) that reads back to the same resolved values (the README's "resolved problems
// always reload", which the run directories rely on).
#include "flexarm/schema/problem.hpp"

#include "fuzz_support.hpp"

namespace {
/// The YAML text without its comment lines.
std::string values_of(const std::string& yaml) {
  std::string out;
  size_t pos = 0;
  while (pos < yaml.size()) {
    size_t end = yaml.find('\n', pos);
    if (end == std::string::npos) end = yaml.size();
    const std::string line = yaml.substr(pos, end - pos);
    if (line.find_first_not_of(' ') == std::string::npos || line[line.find_first_not_of(' ')] != '#') out += line + "\n";
    pos = end + 1;
  }
  return out;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace flexarm;
  fuzz::refused_or_read([&] {
    const Problem p = load_problem_text(fuzz::text_of(data, size), "fuzz.yaml");
    const std::string resolved = to_yaml(p);
    try {
      // to_yaml's comments say where values came from (the file read, EI derived from a section): the
      // values must be a fixed point, the comments need not be
      if (values_of(to_yaml(load_problem_text(resolved, "fuzz.yaml"))) != values_of(resolved))
        fuzz::violated("the resolved problem does not read back to itself:\n" + resolved);
    } catch (const InputError& e) {
      fuzz::violated(std::string("the resolved problem does not reload: ") + e.what() + "\n" + resolved);
    }
  });
  return 0;
}
