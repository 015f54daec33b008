// The one quoting function of every generated script (io/script_string.hpp), against gnuplot itself: no
// text can end a literal (so nothing in a name runs: system(), `...`, a line break), and gnuplot reads
// each literal back as the text, with control and malformed bytes as '?'.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "flexarm/io/gnuplot.hpp"
#include "flexarm/io/process.hpp"
#include "flexarm/io/script_string.hpp"

#include "test_support.hpp"

namespace flexarm {
namespace {

namespace fs = std::filesystem;

TEST(ScriptString, KnownAnswers) {
  EXPECT_EQ(script_text("a\nb\r\x1b[31m\x07"), "a?b??[31m?");
  EXPECT_EQ(script_text(std::string("n\0ul", 4)), "n?ul");
  EXPECT_EQ(script_text("\xc3\xa9t\xc3\xa9 \xe2\x82\xac"), "\xc3\xa9t\xc3\xa9 \xe2\x82\xac");  // UTF-8 kept
  EXPECT_EQ(script_text("\xff\xc3(\xed\xa0\x80\xf4\x90\x80\x80"), "?" "?(???????");  // not UTF-8: '?' a byte
  EXPECT_EQ(script_string("tip [m]"), "'tip [m]'");
  EXPECT_EQ(script_string("it's"), "('it'.sprintf('%c',39).'s')");
  EXPECT_EQ(script_string(""), "''");
  EXPECT_EQ(script_string("x'.system('touch F').'"),
            "('x'.sprintf('%c',39).'.system('.sprintf('%c',39).'touch F'.sprintf('%c',39).').'.sprintf('%c',39).'')");
  EXPECT_EQ(script_string("''"), "(sprintf('%c',39).sprintf('%c',39).'')");
  EXPECT_EQ(octave_string("'a'"), "'''a'''");
}

// Random names (seeded) of any byte, the shell-command attacks among them, as a figure's title, a
// legend and a printed string: gnuplot draws the figure, prints every literal back as the expected text,
// and runs nothing (no file appears but the script's own outputs).
TEST(ScriptString, GnuplotReadsEveryLiteralBackAndRunsNothing) {
  if (!program_on_path("gnuplot")) GTEST_SKIP() << "gnuplot not installed";
  const fs::path dir = testing::scratch("script_string");
  fs::create_directories(dir);
  std::vector<std::string> names = {"x'.system('touch PWNED1').'",
                                    "x\nsystem('touch PWNED2')\n",
                                    "`touch PWNED3`",
                                    "a\\",
                                    "@x",
                                    "'; ! touch PWNED4 ; '",
                                    "''''",
                                    "'''.system('touch PWNED7').'",
                                    "\r\nprint system('touch PWNED5')",
                                    std::string("n\0'.system('touch PWNED6').'", 27)};
  std::mt19937 rng(20261222);
  const std::string alphabet = "'\"`\\@$;!#\n\r\t .()sytemouchPWNED";
  for (int i = 0; i < 1000; ++i) {
    std::string s;
    const int len = static_cast<int>(rng() % 48);
    for (int k = 0; k < len; ++k) {
      s += rng() % 2 ? alphabet[rng() % alphabet.size()] : static_cast<char>(rng() % 256);
    }
    names.push_back(s);
  }
  std::string script = "set terminal pngcairo noenhanced size 400,300\nset output 'fig.png'\nset print 'printed.txt'\n";
  for (const auto& n : names) script += "print " + script_string(n) + "\n";
  script += "set title " + script_string(names[0]) + "\nplot sin(x) title " + script_string(names[1]) + ", cos(x) title " +
            script_string(names.back()) + "\n";
  EXPECT_EQ(run_gnuplot(dir, "names", script), "");
  std::ifstream in(dir / "printed.txt");
  std::string line;
  for (size_t i = 0; i < names.size(); ++i) {
    ASSERT_TRUE(std::getline(in, line)) << "gnuplot printed " << i << " of " << names.size() << " names";
    EXPECT_EQ(line, script_text(names[i])) << "name " << i << ": " << script_string(names[i]);
  }
  EXPECT_FALSE(std::getline(in, line)) << "more lines than names: " << line;
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"fig.png", "gnuplot.log", "names.gp", "printed.txt"}));
}

}  // namespace
}  // namespace flexarm
