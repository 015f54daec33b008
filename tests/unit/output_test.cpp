// The file plumbing of the job layer, by itself: output paths in one spelling, the default run folder
// unique per process, text fit to echo, the commit window that holds a terminating signal while
// results are renamed into place, atomic files, staged folders, the output lock, CSV in and out, and
// the YAML reader's bounds.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/io/interrupt_cleanup.hpp"
#include "flexarm/io/output_lock.hpp"
#include "flexarm/io/yaml_reader.hpp"

#include "test_support.hpp"

namespace flexarm {
namespace {

namespace fs = std::filesystem;

TEST(OutputPath, OneSpellingPerFolderAndNoneForNoFolder) {
  EXPECT_EQ(output_path("out/"), fs::path("out"));
  EXPECT_EQ(output_path("out/."), fs::path("out"));
  EXPECT_EQ(output_path("./out//"), fs::path("out"));
  EXPECT_EQ(output_path("a/../out"), fs::path("out"));
  EXPECT_EQ(output_path("/tmp/x/"), fs::path("/tmp/x"));
  for (const char* bad : {"", ".", "..", "./", "a/..", "/", "../.."}) EXPECT_THROW(output_path(bad), InputError) << bad;
}

TEST(OutputPath, DefaultRunFoldersAreUniquePerProcessAndCall) {
  const fs::path root = testing::scratch("run_paths");
  std::set<std::string> seen;
  for (int i = 0; i < 50; ++i) {
    const fs::path p = new_run_path(root, "a/b c");
    EXPECT_EQ(p.parent_path(), root);
    EXPECT_NE(p.filename().string().find(std::to_string(::getpid())), std::string::npos) << p;
    EXPECT_EQ(p.filename().string().rfind("a_b_c-", 0), 0u) << p;
    fs::create_directories(p);
    EXPECT_TRUE(seen.insert(p.string()).second) << p;
  }
}

TEST(Printable, ControlBytesAreShownAndLongTextCut) {
  EXPECT_EQ(printable("a\x1b[2Jb\x07"), "a\\x1B[2Jb\\x07");
  EXPECT_EQ(printable("l1\nl2\tx"), "l1\\x0Al2\tx");
  EXPECT_EQ(printable("l1\nl2", 200, true), "l1\nl2");
  EXPECT_EQ(printable(std::string(1000, 'x'), 10), "xxxxxxxxxx... (1000 bytes in all)");
}

/// Forks; the child runs `f` and exits 7. @return the child's wait status.
template <typename F>
int in_child(F f) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    f();
    ::_exit(7);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

// A signal inside the window is held; with the results in place and the job's final act it is dropped
// (and so is a later one); with the results not in place it takes effect at the window's end.
TEST(CommitWindow, HoldsASignalAndDropsItOnlyOnceTheResultsAreInPlace) {
  const fs::path d = testing::scratch("commit_window");
  fs::create_directories(d / "staged");
  int s = in_child([&] {
    (void)register_staging_folder((d / "staged").string());
    begin_commit_window();
    ::raise(SIGTERM);
    end_commit_window(true, true);
    ::raise(SIGTERM);
  });
  EXPECT_TRUE(WIFEXITED(s) && WEXITSTATUS(s) == 7) << s;
  EXPECT_TRUE(fs::exists(d / "staged")) << "a dropped signal cleaned up";
  s = in_child([&] {
    (void)register_staging_folder((d / "staged").string());
    begin_commit_window();
    ::raise(SIGTERM);
    end_commit_window(false, true);
  });
  EXPECT_TRUE(WIFSIGNALED(s) && WTERMSIG(s) == SIGTERM) << s;
  EXPECT_FALSE(fs::exists(d / "staged")) << "the held signal did not clean up";
  fs::create_directories(d / "staged2");
  s = in_child([&] {
    (void)register_staging_folder((d / "staged2").string());
    begin_commit_window();
    end_commit_window(true, false);  // a folder inside the job: the job goes on, interruptible
    ::raise(SIGINT);
  });
  EXPECT_TRUE(WIFSIGNALED(s) && WTERMSIG(s) == SIGINT) << s;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), {}};
}

std::vector<fs::path> entries(const fs::path& d) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(d)) out.push_back(e.path().filename());
  return out;
}

TEST(AtomicFile, ReplacesTheContentWholeAndLeavesNoTemporaryBehind) {
  const fs::path d = testing::scratch("atomic_file");
  fs::create_directories(d);
  write_file_atomic(d / "a.txt", "first\n");
  write_file_atomic(d / "a.txt", "second, longer\n");
  EXPECT_EQ(slurp(d / "a.txt"), "second, longer\n");
  EXPECT_EQ(entries(d), std::vector<fs::path>{"a.txt"});  // no temporary left beside it
  // A folder that does not exist: an error naming the path, and nothing written anywhere.
  EXPECT_THROW(write_file_atomic(d / "missing" / "b.txt", "x"), std::exception);
  EXPECT_EQ(entries(d), std::vector<fs::path>{"a.txt"});
}

TEST(StagedFolder, AppearsOnlyOnCommitAndVanishesWithoutIt) {
  const fs::path d = testing::scratch("staged");
  {
    StagedDirectory s(d / "run");
    write_file_atomic(s.path() / "x.csv", "t\n0\n");
    EXPECT_FALSE(fs::exists(d / "run"));
    EXPECT_TRUE(fs::exists(s.path() / "x.csv"));
  }  // not committed: removed, and the final folder never existed
  EXPECT_FALSE(fs::exists(d / "run"));
  for (const auto& e : entries(d)) EXPECT_EQ(e.string().find("run.tmp-"), std::string::npos) << e;
  {
    StagedDirectory s(d / "run");
    write_file_atomic(s.path() / "x.csv", "t\n1\n");
    s.commit();
  }
  EXPECT_EQ(slurp(d / "run" / "x.csv"), "t\n1\n");
  // A non-empty folder is refused before any work unless it is to be replaced; replaced only on commit.
  EXPECT_THROW(StagedDirectory(d / "run"), ExistingOutputError);
  {
    StagedDirectory s(d / "run", ExistingOutput::kReplace);
    write_file_atomic(s.path() / "y.csv", "t\n2\n");
    EXPECT_TRUE(fs::exists(d / "run" / "x.csv"));  // the old results until the commit
    s.commit();
  }
  EXPECT_FALSE(fs::exists(d / "run" / "x.csv"));
  EXPECT_EQ(slurp(d / "run" / "y.csv"), "t\n2\n");
}

TEST(OutputLock, OneWriterPerFolderAndTheLockGoesWithIt) {
  const fs::path d = testing::scratch("lock");
  {
    StagedDirectory s(d / "run");
    // The same process asking again is refused like a second process (flock is per open file).
    std::string msg;
    try {
      StagedDirectory again(d / "run");
    } catch (const InputError& e) {
      msg = e.what();
    }
    EXPECT_NE(msg.find("run"), std::string::npos) << msg;
  }
  EXPECT_NO_THROW(StagedDirectory(d / "run"));  // released with its holder
}

TEST(Csv, ATableWrittenIsReadBackByNameInAnyOrder) {
  const fs::path d = testing::scratch("csv");
  fs::create_directories(d);
  Table t;
  t.columns = {"t", "a", "b"};
  t.rows = {{0.0, 1.5, -2.0}, {0.1, 0.125, 3e-7}};
  write_file_atomic(d / "t.csv", to_csv(t));
  const Mat m = read_csv_columns((d / "t.csv").string(), {"b", "t"});
  ASSERT_EQ(m.rows(), 2);
  ASSERT_EQ(m.cols(), 2);
  EXPECT_EQ(m(0, 0), -2.0);
  EXPECT_EQ(m(1, 0), 3e-7);
  EXPECT_EQ(m(1, 1), 0.1);
  EXPECT_EQ(read_csv_header((d / "t.csv").string()), (std::vector<std::string>{"t", "a", "b"}));
  // A missing column and a bad cell are named with the file (and the row).
  std::string msg;
  try {
    (void)read_csv_columns((d / "t.csv").string(), {"c"});
  } catch (const InputError& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("t.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("c"), std::string::npos) << msg;
  std::ofstream(d / "bad.csv") << "t,a\n0,1\n0.1,x\n";
  msg.clear();
  try {
    (void)read_csv_columns((d / "bad.csv").string(), {"a"});
  } catch (const InputError& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("bad.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("3"), std::string::npos) << msg;  // row 3 of the file (the header is row 1)
}

TEST(YamlReader, AnAliasBombIsRefusedBeforeItExpands) {
  // Nine levels of nine aliases: 9^9 nodes if expanded.
  std::string text = "a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 9; ++i) {
    text += fmt::format("a{}: &a{} [", i, i);
    for (int k = 0; k < 9; ++k) text += fmt::format("{}*a{}", k ? ", " : "", i - 1);
    text += "]\n";
  }
  EXPECT_THROW((void)io::load_yaml_document(text, "bomb.yaml"), InputError);
  EXPECT_NO_THROW((void)io::load_yaml_document("a: [1, 2]\nb: {c: 3}\n", "small.yaml"));
}

}  // namespace
}  // namespace flexarm
