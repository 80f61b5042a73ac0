#include "common/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>

#include "common/cli.h"
#include "common/created_folders.h"
#include "common/error.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(AtomicFile, FailedWriteKeepsThePreviousContent) {
  const std::string dir = test::makeScratchDir("atomic");
  const std::string path = dir + "/out.txt";
  writeFileAtomically(path, [](std::ostream& o) { o << "first"; });
  EXPECT_THROW(writeFileAtomically(path,
                                   [](std::ostream& o) {
                                     o << "partial";
                                     throw Error("simulated failure");
                                   }),
               Error);
  EXPECT_EQ(slurp(path), "first");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(AtomicFile, MissingFolderIsNamed) {
  try {
    writeFileAtomically("/nonexistent-aam25d/x.txt", [](std::ostream& o) { o << "x"; });
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-aam25d/x.txt"), std::string::npos);
  }
}

// In a child process: the tool's body under runTool() with deferred interrupts. Returns how the
// child ended, as a shell reports it (the code, or 128 + the signal).
int runToolInChild(const std::function<void()>& body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int rc = runTool("interrupt-test", "", [&] {
      body();
      return 0;
    });
    ::_exit(rc == 0 ? 0 : 100 + rc);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(DeferredInterrupt, FirstSignalStopsAtTheNextCheckAfterTheCleanUp) {
  const std::string dir = test::makeScratchDir("interrupt");
  const std::string made = dir + "/made", pending = made + "/.pending";
  const int rc = runToolInChild([&] {
    CreatedFolders created(made);
    fs::create_directories(made);
    deferInterrupts();
    std::raise(SIGINT);  // deferred: the step goes on
    {
      struct Pending {  // like aam25d-fit's unfinished video folder
        std::string path;
        ~Pending() { fs::remove_all(path); }
      } unfinished{pending};
      fs::create_directories(pending);
      writeFileAtomically(pending + "/frame.pts", [](std::ostream& o) { o << "finished step"; });
      if (fs::file_size(pending + "/frame.pts") == 0) ::_exit(3);
      throwIfInterrupted();  // the next step's check
      ::_exit(4);            // not reached
    }
  });
  EXPECT_EQ(rc, 128 + SIGINT);
  EXPECT_FALSE(fs::exists(made)) << "the pending folder and the folder left empty are removed";
  fs::remove_all(dir);
}

TEST(DeferredInterrupt, SecondSignalEndsAtOnce) {
  const int rc = runToolInChild([] {
    deferInterrupts();
    std::raise(SIGTERM);
    std::raise(SIGTERM);
    ::_exit(5);  // not reached
  });
  EXPECT_EQ(rc, 128 + SIGTERM);
}

TEST(DeferredInterrupt, NoSignalNoThrow) {
  EXPECT_EQ(runToolInChild([] {
              deferInterrupts();
              throwIfInterrupted();
            }),
            0);
}

}  // namespace
}  // namespace aam25d
