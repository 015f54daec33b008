// Names reaching figures (io/script_string.hpp): any bytes as a name. The gnuplot expression has the one
// shape its scanner reads safely (single-quoted runs without a quote, sprintf('%c',39) for each quote,
// joined by '.'), no control byte, and reads back as script_text, which is UTF-8 and idempotent; every
// 512th input also goes through a real gnuplot, which must print it back and create no other file.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "flexarm/io/gnuplot.hpp"
#include "flexarm/io/process.hpp"
#include "flexarm/io/input_file.hpp"
#include "flexarm/io/script_string.hpp"

#include "fuzz_support.hpp"

namespace {

/// The text of a script_string expression, read as gnuplot's scanner reads it; empty + false if its shape
/// is any other.
bool read_back(const std::string& e, std::string& text) {
  text.clear();
  auto segment = [&](size_t& i) {  // 'chars' with no quote inside
    if (e[i] != '\'') return false;
    const size_t end = e.find('\'', i + 1);
    if (end == std::string::npos) return false;
    text += e.substr(i + 1, end - i - 1);
    i = end + 1;
    return true;
  };
  const std::string quote = "sprintf('%c',39)";
  if (e.empty()) return false;
  if (e[0] == '\'') {
    size_t i = 0;
    return segment(i) && i == e.size();
  }
  if (e.front() != '(' || e.back() != ')') return false;
  for (size_t i = 1; i < e.size() - 1;) {
    if (e.compare(i, quote.size(), quote) == 0) {
      text += '\'';
      i += quote.size();
    } else if (!segment(i)) {
      return false;
    }
    if (i < e.size() - 1 && e[i++] != '.') return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace flexarm;
  const std::string name = fuzz::text_of(data, size);
  const std::string text = script_text(name), expr = script_string(name);
  if (script_text(text) != text) fuzz::violated("script_text is not idempotent");
  try {
    require_utf8(text, "script_text");
  } catch (const InputError& e) {
    fuzz::violated(std::string("script_text is not UTF-8: ") + e.what());
  }
  for (const char c : expr)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) fuzz::violated("a control byte in the expression");
  std::string back;
  if (!read_back(expr, back) || back != text) fuzz::violated("the expression does not read back as script_text: " + expr);
  static long count = 0;
  if (++count % 512 == 1 && program_on_path("gnuplot")) {
    const auto dir = std::filesystem::path(fuzz::as_file("", "gnuplot.marker")).parent_path() / "gp";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const std::string script = "set print 'out.txt'\nprint " + expr + "\nset terminal pngcairo size 200,100\n"
                               "set output 'f.png'\nset title " + expr + "\nplot sin(x) title " + expr + "\n";
    if (!run_gnuplot(dir, "s", script).empty()) fuzz::violated("gnuplot failed on " + expr);
    std::ifstream in(dir / "out.txt");
    std::string line;
    std::getline(in, line);
    if (line != text) fuzz::violated("gnuplot printed '" + line + "' for " + expr);
    int files = 0;
    for (const auto& f : std::filesystem::directory_iterator(dir)) files += f.is_regular_file();
    if (files != 4) fuzz::violated("gnuplot created a file the script did not name, for " + expr);
  }
  return 0;
}
