// Issue #31, the second hostile-input round: each defect found by attacking the CLI, as the attack. No
// text reaches a shell command through a gnuplot script; every accepted option runs; output paths have
// one spelling and default folders are unique per process; every input's cost is bounded before any work
// (aliases, log memory, line lengths, echoed text); the Riccati reader is as strict as the others.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using flexarm::testing::CmdResult;
using flexarm::testing::run;
using flexarm::testing::run_shell;
using flexarm::testing::scratch;
using flexarm::testing::slurp;
const std::string kSource = FLEXARM_SOURCE_DIR;
const std::string kPaper = kSource + "/problems/paper.yaml";

/// Every file under `dir` whose name starts with PWNED (what the injected commands would create).
std::vector<std::string> planted(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().rfind("PWNED", 0) == 0) out.push_back(e.path().string());
  return out;
}

/// `flexarm ARGS` with `dir` as the working folder.
CmdResult run_in(const fs::path& dir, const std::string& args) {
  return run_shell("cd '" + dir.string() + "' && " + FLEXARM_BINARY + " " + args);
}

// The critical one: a name that closes gnuplot's quote and calls system(). Three ways in (a problem's
// name in linearize, a tune job's name, a log's column names in identify --modal); gnuplot draws every
// figure and runs nothing.
TEST(Hostile, NamesReachingGnuplotRunNoCommand) {
  if (run_shell("command -v gnuplot").code != 0) GTEST_SKIP() << "gnuplot not installed";
  const fs::path d = scratch("hostile_gnuplot");
  fs::create_directories(d);
  const std::string attack = "x'.system('touch PWNED').'";
  CmdResult r = run_in(d, "linearize " + kPaper + " --set \"name=" + attack + "\" --out lin");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(d / "lin" / "plots" / "bode.png")) << r.out;

  std::string job = slurp(kSource + "/problems/tune/rigid_ct_lqr.yaml");
  job.replace(job.find("name: rigid_ct_lqr"), 18, "name: \"" + attack + "\"");
  job.replace(job.find("t_end: 20.0"), 11, "t_end: 0.5");
  std::ofstream(d / "job.yaml") << job;
  r = run_in(d, "tune job.yaml --max-evaluations 3 --progress none --out tune");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(d / "tune" / "plots" / "convergence.png")) << r.out;

  {
    std::ofstream csv(d / "log.csv");
    csv << "t,u,y'.system('touch PWNED2').'\n";
    double x = 0, v = 0;
    for (int k = 0; k < 600; ++k) {  // a lightly damped resonance driven by a square wave
      const double u = (k / 37) % 2 ? 1.0 : -1.0;
      csv << fmt::format("{},{},{}\n", 0.01 * k, u, x);
      for (int s = 0; s < 10; ++s) {
        const double a = u - 0.4 * v - 25.0 * x;
        v += 0.001 * a;
        x += 0.001 * v;
      }
    }
  }
  r = run_in(d, "identify log.csv --modal 1 --inputs u --outputs \"y'.system('touch PWNED2').'\" --out id");
  EXPECT_TRUE(r.code == 0 || r.code == 3) << r.out;
  EXPECT_TRUE(fs::exists(d / "id" / "plots" / "validation.png")) << r.out;
  EXPECT_EQ(planted(d), std::vector<std::string>{});
}

// DIR/ is DIR: one lock, one staging folder beside it, nothing left inside; '' is refused, not the default.
TEST(Hostile, OutputPathsHaveOneSpelling) {
  const fs::path d = scratch("hostile_paths");
  fs::create_directories(d);
  CmdResult r = run_in(d, "simulate " + kPaper + " --controller pd --t-end 0.05 --no-plots --out out/");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(d / "out" / "pd.csv"));
  for (const auto& e : fs::directory_iterator(d / "out"))
    EXPECT_NE(e.path().filename().string().front(), '.') << e.path();
  for (const auto& e : fs::directory_iterator(d)) EXPECT_TRUE(e.path().filename() == "out") << e.path();
  r = run_in(d, "simulate " + kPaper + " --controller pd --t-end 0.05 --no-plots --out out/./");
  EXPECT_EQ(r.code, 2) << r.out;  // the same folder: not empty
  EXPECT_NE(r.out.find("--force"), std::string::npos) << r.out;
  for (const char* bad : {"''", ".", "..", "out/.."}) {
    r = run_in(d, std::string("simulate ") + kPaper + " --controller pd --t-end 0.05 --no-plots --out " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.out;
  }
  EXPECT_FALSE(fs::exists(d / "results")) << "a refused --out fell back to the default folder";
  // A symbolic link planted at <out>.lock is refused, its target never created.
  fs::create_symlink(d / "target", d / "link.lock");
  r = run_in(d, "simulate " + kPaper + " --controller pd --t-end 0.05 --no-plots --out link");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("symbolic link"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "target"));
}

// A sweep script's simultaneous runs without --out each get a folder of their own.
TEST(Hostile, SimultaneousRunsWithoutOutGetTheirOwnFolders) {
  const fs::path d = scratch("hostile_parallel");
  fs::create_directories(d);
  std::string cmd = "cd '" + d.string() + "' || exit 1; ";
  for (int i = 0; i < 6; ++i)
    cmd += std::string(FLEXARM_BINARY) + " simulate " + kPaper + " --controller pd --t-end 0.05 --no-plots > log" +
           std::to_string(i) + ".txt 2>&1 & ";
  cmd += "wait; cat log*.txt | grep -c '^results:'";
  const CmdResult r = run_shell(cmd);
  EXPECT_EQ(r.out, "6\n") << slurp(d / "log0.txt") << slurp(d / "log1.txt");
  int folders = 0;
  for (const auto& e : fs::directory_iterator(d / "results")) folders += fs::exists(e.path() / "pd.csv");
  EXPECT_EQ(folders, 6);
}

// The cost of any input is bounded before any work: an alias bomb (in a file and in a --set value), a
// log that would not fit in memory, a CSV header of megabytes, whose message is not the header.
TEST(Hostile, EveryInputsCostIsBoundedBeforeAnyWork) {
  const fs::path d = scratch("hostile_cost");
  fs::create_directories(d);
  std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 10; ++i) {
    bomb += fmt::format("a{}: &a{} [", i, i);
    for (int k = 0; k < 10; ++k) bomb += fmt::format("{}*a{}", k ? ", " : "", i - 1);
    bomb += "]\n";
  }
  std::ofstream(d / "bomb.yaml") << slurp(kPaper) << "\nextra:\n" << [&] {
    std::string indented;
    for (size_t at = 0; at < bomb.size();) {
      const size_t e = bomb.find('\n', at);
      indented += "  " + bomb.substr(at, e - at + 1);
      at = e + 1;
    }
    return indented;
  }();
  auto t0 = std::chrono::steady_clock::now();
  CmdResult r = run("simulate " + (d / "bomb.yaml").string() + " --no-plots --out " + (d / "o1").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("aliases expand"), std::string::npos) << r.out;
  r = run("simulate " + kPaper + " --no-plots --set 'name=" + std::string("[*a]") + "' --out " + (d / "o2").string());
  EXPECT_EQ(r.code, 2) << r.out;
  std::string set_bomb = "{a: &a [x, x, x, x, x, x, x, x]";
  std::string prev = "a";
  for (int i = 0; i < 9; ++i) {
    const std::string n = fmt::format("b{}", i);
    set_bomb += fmt::format(", {0}: &{0} [*{1}, *{1}, *{1}, *{1}, *{1}, *{1}, *{1}, *{1}]", n, prev);
    prev = n;
  }
  set_bomb += "}";
  r = run("simulate " + kPaper + " --no-plots --set 'trajectory=" + set_bomb + "' --out " + (d / "o3").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("aliases expand"), std::string::npos) << r.out;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0);

  r = run("simulate " + kPaper + " --no-plots --set simulation.output_period=1e-7 --set simulation.t_end=1 --out " +
          (d / "o4").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("GB of memory"), std::string::npos) << r.out;

  {
    std::ofstream csv(d / "wide.csv");
    csv << "t";
    for (int i = 0; i < 300000; ++i) csv << ",column" << i;
    csv << "\n0,1\n";
  }
  r = run("identify " + (d / "wide.csv").string() + " --modal 1 --inputs u --outputs y --out " + (d / "o5").string());
  EXPECT_EQ(r.code, 2) << r.out.substr(0, 400);
  EXPECT_LT(r.out.size(), 5000u) << "the header is echoed";
  for (const char* o : {"o1", "o2", "o3", "o4", "o5"}) EXPECT_FALSE(fs::exists(d / o)) << o;
}

// The minor defects of the issue, each the input that showed it.
TEST(Hostile, TheMinorDefectsAreRefusedWithTheirReason) {
  const fs::path d = scratch("hostile_minor");
  fs::create_directories(d);
  auto refused = [&](const std::string& args, const std::string& says) {
    SCOPED_TRACE(args);
    const CmdResult r = run(args);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(says), std::string::npos) << r.out;
  };
  const std::string sim = "simulate " + kPaper + " --controller pd --t-end 0.05 --no-plots ";
  refused(sim + "--seed 99999999999999999999", "out of range");
  refused(sim + "--seed 0x10", "not a decimal integer");
  refused(sim + "--seed 010", "not a decimal integer");
  refused("simulate " + kPaper + " --no-plots --set 'run={controllers: [pd, pd]}'", "listed twice");
  refused("model " + kPaper + " --qdot 1e300,0,0,0,0,0", "overflows");
  refused(sim + "--set 'name=a\n---\nb'", "a second YAML document");  // was cut to 'a' silently
  {
    std::ofstream(d / "late.csv") << "t,tau1,tau2\n2.0,0.1,0.0\n";
    refused(sim + "--torque " + (d / "late.csv").string(), "starts at t = 2");
  }
  {
    std::ofstream log(d / "log.csv");
    log << "t,tau1,tau2\n";
    for (int k = 0; k < 200; ++k) log << fmt::format("{},{},{}\n", 0.01 * k, k % 7, k % 3);
  }
  refused("identify " + (d / "log.csv").string() + " --modal 1 --inputs tau1 --outputs tau2,tau2", "given twice");
  refused("identify " + (d / "log.csv").string() + " --problem " + kPaper + " --estimate , --json", "is an option");
  // A documented optional key on a problem that leaves it out is set; an unknown one still is not, naming
  // the keys the reader knows there.
  {
    const CmdResult r = run(sim + "--set 'initial_state.q=[0.05, 0, 0, 0, 0, 0]' --out " + (d / "q").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(slurp(d / "q" / "problem.resolved.yaml").find("initial_state"), std::string::npos);
    refused(sim + "--set plant.payload.mas=1", "allowed here: mass");
  }
  // An escape sequence in a name is shown, not sent to the terminal.
  const CmdResult e = run(sim + "--set 'name=a\x1b[2Jb\x07' --out " + (d / "esc").string());
  EXPECT_EQ(e.code, 0) << e.out;
  EXPECT_EQ(e.out.find('\x1b'), std::string::npos);
  EXPECT_EQ(e.out.find('\x07'), std::string::npos);
  EXPECT_NE(e.out.find("a\\x1B[2Jb\\x07"), std::string::npos) << e.out;
  // A tuning job: a scenario name over two lines, and a grid of 10^6 scenarios.
  std::string job = slurp(kSource + "/problems/tune/rigid_ct_lqr.yaml");
  std::string bad_name = job;
  bad_name.replace(bad_name.find("{name: offset,"), 14, "{name: \"off\\nset\",");
  std::ofstream(d / "name.yaml") << bad_name;
  refused("tune " + (d / "name.yaml").string() + " --no-plots --out " + (d / "t1").string(), "one line");
  std::string grid = job + "grid:\n";
  for (int i = 0; i < 6; ++i)
    grid += fmt::format("  \"controllers.ct_pid.ki[{}]\": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]\n", i % 2);
  std::ofstream(d / "grid.yaml") << grid;
  const CmdResult g = run("tune " + (d / "grid.yaml").string() + " --no-plots --out " + (d / "t2").string());
  EXPECT_EQ(g.code, 2) << g.out;
}

// Every NLopt algorithm a tuning job names: it runs to a summary or is refused before any work (the MLSL
// family and the augmented Lagrangians crashed; GN_AGS crashed while writing the summary).
TEST(Hostile, EveryNloptAlgorithmOfAJobRunsOrIsRefused) {
  const fs::path d = scratch("hostile_nlopt");
  fs::create_directories(d);
  std::string job = slurp(kSource + "/problems/tune/rigid_ct_lqr.yaml");
  job.replace(job.find("t_end: 20.0"), 11, "t_end: 0.2");
  for (const char* alg : {"GN_AGS", "GN_MLSL", "GN_MLSL_LDS", "G_MLSL", "LN_AUGLAG", "LN_AUGLAG_EQ", "AUGLAG",
                          "AUGLAG_EQ", "LN_NEWUOA", "LN_PRAXIS", "GN_ORIG_DIRECT"}) {
    SCOPED_TRACE(alg);
    std::string text = job;
    const std::string from = "search: {algorithm: LN_BOBYQA, max_evaluations: 200, xtol_rel: 1.0e-6}";
    text.replace(text.find(from), from.size(), fmt::format("search: {{algorithm: {}, max_evaluations: 8}}", alg));
    const fs::path f = d / (std::string(alg) + ".yaml"), out = d / alg;
    std::ofstream(f) << text;
    const CmdResult r = run("tune " + f.string() + " --json --progress none --no-plots --out " + out.string());
    const bool auglag = std::string(alg).find("AUGLAG") != std::string::npos;
    if (auglag || std::string(alg) == "GN_AGS") {  // GN_AGS: Debian's NLopt 2.7 cannot run it
      EXPECT_EQ(r.code, 2) << r.out;
      EXPECT_NE(r.out.find(auglag ? "augmented Lagrangian" : "cannot run it"), std::string::npos) << r.out;
      EXPECT_FALSE(fs::exists(out));
      continue;
    }
    EXPECT_TRUE(r.code == 0 || r.code == 3) << r.out;
    EXPECT_TRUE(fs::exists(out / "summary.json")) << r.out;
    EXPECT_FALSE(fs::exists(out.string() + ".lock"));
  }
}

}  // namespace

namespace {

// tune on SIGTERM or SIGHUP: the note how to resume, the signal's own exit status (143, 129: not 130), no
// lock left; a journal line edited to another valid entry is refused on resume.
TEST(Hostile, TuneStopsOnEachSignalAsTheOtherCommandsAndKeepsAnHonestJournal) {
  const fs::path d = scratch("hostile_tune_signals");
  fs::create_directories(d);
  std::string job = slurp(kSource + "/problems/tune/rigid_ct_lqr.yaml");
  job.replace(job.find("t_end: 20.0"), 11, "t_end: 2.0");
  std::ofstream(d / "job.yaml") << job;
  for (const int sig : {SIGTERM, SIGHUP}) {
    SCOPED_TRACE(sig);
    const fs::path out = d / fmt::format("run{}", sig);
    const std::string cmd = fmt::format(
        "{} tune {} --progress none --no-plots --out {} > {}.log 2>&1 & p=$!; "
        "for i in $(seq 200); do [ -s {}/journal.jsonl ] && break; sleep 0.05; done; kill -{} $p; wait $p; echo $?",
        FLEXARM_BINARY, (d / "job.yaml").string(), out.string(), out.string(), out.string(), sig);
    const CmdResult r = run_shell(cmd);
    EXPECT_EQ(r.out, fmt::format("{}\n", 128 + sig)) << slurp(out.string() + ".log");
    EXPECT_NE(slurp(out.string() + ".log").find("--resume"), std::string::npos) << slurp(out.string() + ".log");
    EXPECT_FALSE(fs::exists(out.string() + ".lock"));
    EXPECT_TRUE(fs::exists(out / "journal.jsonl"));
  }
  // Edit the first journaled value to a better one, keeping the line valid JSON.
  const fs::path journal = d / fmt::format("run{}", SIGTERM) / "journal.jsonl";
  std::string text = slurp(journal);
  const size_t at = text.find("\"value\":");
  ASSERT_NE(at, std::string::npos) << text;
  const size_t end = text.find_first_of(",}", at);
  text.replace(at, end - at, "\"value\":1e-9");
  std::ofstream(journal, std::ios::trunc) << text;
  const CmdResult r = run("tune --resume " + journal.parent_path().string() + " --progress none --no-plots");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("checksum"), std::string::npos) << r.out;
}

}  // namespace
