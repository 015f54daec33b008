// The file plumbing of the job layer, by itself: output paths in one spelling, the default run folder
// unique per process, text fit to echo, and the commit window that holds a terminating signal while
// results are renamed into place.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "flexarm/core/error.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/interrupt_cleanup.hpp"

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

}  // namespace
}  // namespace flexarm
