// aam25d-build interrupted (issue 6): SIGKILL at random points of a small --2d build (four IMM
// images, a second or two) and at the final write itself (the moment its temporary file appears
// and the moment it is closed, seen through inotify), then SIGINT. The target path must hold the
// previous complete model (byte for byte) or a complete new one, never a partial file; a later
// build must not trip over anything left behind. SIGINT must end the build by that signal
// (exit status 130) with no temporary file left.
// Found: a SIGKILL inside the final write leaves the hidden temporary .face.tmp-PID-N.aam25d
// beside the target (nothing can remove it after SIGKILL); it is never read, and later builds
// write their own and replace the target. SIGINT removes it (common/atomic_file.h).
#include <signal.h>
#include <sys/inotify.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "common/error.h"
#include "common/model_file.h"
#include "gtest/gtest.h"
#include "test_data.h"

namespace aam25d {
namespace {

using test::fileBytes;
using test::waitStatus;

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

bool isTemporary(const std::string& name) { return name.find(".tmp-") != std::string::npos; }

std::vector<std::string> temporariesIn(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (isTemporary(e.path().filename().string())) out.push_back(e.path().filename().string());
  return out;
}

// The build as a child process (stdout/stderr to `log`).
pid_t startBuild(const std::string& images, const std::string& target, const std::string& log) {
  return test::startProcess({test::toolPath("aam25d-build"), "--2d", images, "-o", target}, log);
}

// Waits for inotify `mask` on a temporary file in the watched folder (or the child's end), then
// sends `sig`. Returns true when the event was seen.
bool signalOnEvent(int inotify_fd, pid_t pid, uint32_t mask, int sig) {
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  alignas(inotify_event) char buf[4096];
  while (Clock::now() < deadline) {
    const ssize_t n = ::read(inotify_fd, buf, sizeof buf);
    if (n > 0) {
      for (char* p = buf; p < buf + n;) {
        const auto* ev = reinterpret_cast<const inotify_event*>(p);
        if ((ev->mask & mask) && ev->len > 0 && isTemporary(ev->name)) {
          ::kill(pid, sig);
          return true;
        }
        p += sizeof(inotify_event) + ev->len;
      }
      continue;
    }
    siginfo_t info{};
    if (::waitid(P_PID, pid, &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == pid) {
      ADD_FAILURE() << "the build ended before the event";  // left for waitStatus to reap
      return false;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  ::kill(pid, SIGKILL);
  return false;
}

class BuildInterruption : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::is_directory(test::sharedData("imm"))) GTEST_SKIP() << "no shared data";
    dir_ = test::makeScratchDir("build-interruption");
    images_ = dir_ + "/imm";
    fs::create_directories(images_);
    fs::create_directories(dir_ + "/out");
    for (const char* stem : {"01-1m", "01-2m", "02-1m", "02-2m"})
      for (const char* ext : {".jpg", ".dat"})
        fs::copy_file(test::sharedData(std::string("imm/") + stem + ext),
                      images_ + "/" + stem + ext);
    target_ = dir_ + "/out/face.aam25d";
    log_ = dir_ + "/build.log";
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }

  // A complete build into the target; returns its wall time.
  double completeBuild() {
    const auto t0 = Clock::now();
    const int rc = waitStatus(startBuild(images_, target_, log_));
    EXPECT_EQ(rc, 0) << log();
    return std::chrono::duration<double>(Clock::now() - t0).count();
  }
  std::string log() const {
    std::ifstream in(log_);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  // The target holds the previous model's bytes, or a complete model (the kill came after the
  // rename), or nothing when there was no previous one.
  void expectPreviousOrComplete(const std::vector<uint8_t>& previous, const std::string& when) {
    if (!fs::exists(target_)) {
      EXPECT_TRUE(previous.empty()) << when << ": the previous model is gone";
      return;
    }
    const std::vector<uint8_t> now = fileBytes(target_);
    if (now == previous) return;
    EXPECT_NO_THROW(loadModel(target_)) << when << ": the target is not a complete model";
  }
  std::string dir_, images_, target_, log_;
};

TEST_F(BuildInterruption, SigkillLeavesThePreviousModelOrACompleteOne) {
  const double seconds = completeBuild();
  std::vector<uint8_t> previous = fileBytes(target_);
  ASSERT_FALSE(previous.empty());
  // Kill times spread over the run, from start-up to past the final write.
  std::mt19937 rng(20261215);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int leftovers = 0, kills = 0;
  const int runs = 5;
  for (int i = 0; i < runs; ++i) {
    const double at = seconds * (0.1 + 1.0 * (i + u(rng)) / runs);
    const pid_t pid = startBuild(images_, target_, log_);
    std::this_thread::sleep_for(std::chrono::duration<double>(at));
    ::kill(pid, SIGKILL);
    const int rc = waitStatus(pid);
    kills += rc == 128 + SIGKILL;
    expectPreviousOrComplete(previous, "killed at " + std::to_string(at) + " s");
    const auto tmp = temporariesIn(dir_ + "/out");
    for (const auto& t : tmp) EXPECT_EQ(t[0], '.') << "not a hidden temporary name: " << t;
    std::printf("kill at %.2f s of %.2f: exit %d, target %s, %zu temporaries\n", at, seconds, rc,
                fileBytes(target_) == previous ? "previous" : "new complete", tmp.size());
    previous = fileBytes(target_);
  }
  // Killed inside the final write: as its temporary appears, and once it is written and closed
  // (before the fsync and rename).
  for (uint32_t event : {IN_CREATE, IN_CLOSE_WRITE}) {
    const int fd = ::inotify_init1(IN_NONBLOCK);
    ASSERT_GE(fd, 0);
    ASSERT_GE(::inotify_add_watch(fd, (dir_ + "/out").c_str(), event), 0);
    const pid_t pid = startBuild(images_, target_, log_);
    const bool seen = signalOnEvent(fd, pid, event, SIGKILL);
    ::close(fd);
    const int rc = waitStatus(pid);
    EXPECT_TRUE(seen);
    // On a loaded machine the build may finish between the event and the kill (then complete).
    EXPECT_TRUE(rc == 128 + SIGKILL || rc == 0) << rc << "\n" << log();
    // SIGKILL lands a few system calls later: the rename may just have happened.
    expectPreviousOrComplete(previous, "killed in the final write");
    std::printf("kill at the temporary's %s: target %s\n",
                event == IN_CREATE ? "creation" : "close",
                fileBytes(target_) == previous ? "previous" : "new complete");
    previous = fileBytes(target_);
    const auto tmp = temporariesIn(dir_ + "/out");
    for (const auto& t : tmp) EXPECT_EQ(t[0], '.') << "not a hidden temporary name: " << t;
    ++kills;
    std::printf("  exit %d, %zu temporaries in the folder\n", rc, tmp.size());
  }
  // A later build is not disturbed by what the kills left: it replaces the target. (The
  // temporaries of killed writes stay: nothing can remove them after SIGKILL.)
  leftovers = static_cast<int>(temporariesIn(dir_ + "/out").size());
  completeBuild();
  EXPECT_NO_THROW(loadModel(target_));
  std::printf("%d kills, %d temporaries left by SIGKILL (hidden .NAME.tmp-PID-N names)\n", kills,
              leftovers);
}

TEST_F(BuildInterruption, SigintStopsCleanly) {
  completeBuild();
  const std::vector<uint8_t> previous = fileBytes(target_);
  // During the computation...
  pid_t pid = startBuild(images_, target_, log_);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGINT);
  EXPECT_EQ(waitStatus(pid), 128 + SIGINT) << log();
  EXPECT_EQ(fileBytes(target_), previous);
  EXPECT_TRUE(temporariesIn(dir_ + "/out").empty());
  // ...and inside the final write, when the temporary exists: the handler removes it.
  const int fd = ::inotify_init1(IN_NONBLOCK);
  ASSERT_GE(fd, 0);
  ASSERT_GE(::inotify_add_watch(fd, (dir_ + "/out").c_str(), IN_CREATE), 0);
  pid = startBuild(images_, target_, log_);
  EXPECT_TRUE(signalOnEvent(fd, pid, IN_CREATE, SIGINT));
  ::close(fd);
  const int rc = waitStatus(pid);
  EXPECT_TRUE(rc == 128 + SIGINT || rc == 0) << rc << "\n" << log();  // 0: it won the race
  if (rc == 0) std::printf("the build finished before SIGINT landed\n");
  expectPreviousOrComplete(previous, "SIGINT in the write");
  EXPECT_TRUE(temporariesIn(dir_ + "/out").empty()) << temporariesIn(dir_ + "/out")[0];
}

}  // namespace
}  // namespace aam25d
