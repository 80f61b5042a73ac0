#include "test_data.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <stdexcept>
#include <vector>

namespace aam25d::test {
namespace fs = std::filesystem;

std::string sharedDataDir() {
  const char* env = std::getenv("AAM25D_DATA");
  return env && *env ? std::string(env) : std::string(AAM25D_DEFAULT_SHARED_DATA);
}

std::string sharedData(const std::string& rel) { return sharedDataDir() + "/" + rel; }

bool haveSharedData() { return fs::is_directory(sharedDataDir()); }

namespace {

// Under CI=true (set by CI, .ci/run) the real data is required: a missing folder fails every
// test binary at start, naming it, instead of letting the tests that need it skip.
bool ciRequiresSharedData() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

// The data sets the tests read (tests skip per test when one is absent, outside CI).
const char* const kSharedDataFolders[] = {"imm", "stereo-chessboard", "utwente-3cam"};

class SharedDataRequiredUnderCi : public ::testing::Environment {
 public:
  void SetUp() override {
    if (!ciRequiresSharedData()) return;
    if (!haveSharedData())
      FAIL() << "CI=true and no real data folder at " << sharedDataDir()
             << " (AAM25D_DATA, default ../shared/data beside the repository)";
    for (const char* folder : kSharedDataFolders)
      if (!fs::is_directory(sharedData(folder)))
        FAIL() << "CI=true and the real data folder " << sharedData(folder) << " is missing";
  }
};

[[maybe_unused]] const ::testing::Environment* const kSharedDataCheck =
    ::testing::AddGlobalTestEnvironment(new SharedDataRequiredUnderCi);

}  // namespace

std::string repoData(const std::string& rel) { return std::string(AAM25D_REPO_DATA) + "/" + rel; }

std::string toolPath(const std::string& name) { return std::string(AAM25D_TOOLS_DIR) + "/" + name; }

namespace {

// The scratch folders this process made, removed when its tests end: every passing run used to
// leave its folders in the temporary directory (a full suite about 500, 1.4 GB). They stay
// when a test failed (their paths printed, to look into) or AAM25D_KEEP_SCRATCH=1.
std::vector<std::string>& scratchDirs() {
  static std::vector<std::string> dirs;
  return dirs;
}

class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    const char* keep_env = std::getenv("AAM25D_KEEP_SCRATCH");
    const bool keep = ::testing::UnitTest::GetInstance()->Failed() ||
                      (keep_env != nullptr && std::string(keep_env) == "1");
    for (const std::string& dir : scratchDirs()) {
      if (keep) {
        if (fs::exists(dir)) std::fprintf(stderr, "scratch folder kept: %s\n", dir.c_str());
        continue;
      }
      std::error_code ignored;
      fs::remove_all(dir, ignored);
    }
  }
};

[[maybe_unused]] const ::testing::Environment* const kScratchCleanup =
    ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

}  // namespace

std::string makeScratchDir(const std::string& tag) {
  std::random_device rd;
  fs::path dir = fs::temp_directory_path() /
                 ("aam25d-test-" + tag + "-" + std::to_string(rd()) + std::to_string(rd()));
  fs::create_directories(dir);
  scratchDirs().push_back(dir.string());
  return dir.string();
}

bool quickMode() {
  const char* quick = std::getenv("AAM25D_TEST_QUICK");
  return quick != nullptr && std::string(quick) == "1";
}

void buildOnce(const std::string& path, const std::function<void()>& build) {
  if (fs::exists(path)) return;
  fs::create_directories(fs::path(path).parent_path());
  const std::string lock_path = path + ".lock";
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open the lock file " + lock_path);
  ::flock(fd, LOCK_EX);  // released by close, or by the kernel if this process dies
  try {
    if (!fs::exists(path)) build();
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
}

int runCommand(const std::string& command, std::string* output) {
  std::string full = command + " 2>&1";
  FILE* pipe = ::popen(full.c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buffer;
  std::string text;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) text.append(buffer.data(), n);
  int status = ::pclose(pipe);
  if (output) *output = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string shellQuoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::vector<uint8_t> fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

int startProcess(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

int waitStatus(int pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace aam25d::test
