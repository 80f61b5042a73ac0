#pragma once
// Where tests find data: the real files (AAM25D_DATA, default ../shared/data beside the
// repository), the repository's own data/ folder, the built tools, and a fresh scratch folder.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace aam25d::test {

// Real data; tests skip when it is absent, except under CI=true, where a missing data folder
// fails every test binary at start (a gtest environment in test_data.cpp).
std::string sharedDataDir();
std::string sharedData(const std::string& rel);  // sharedDataDir() + "/" + rel
bool haveSharedData();
std::string repoData(const std::string& rel);        // files carried by the repository
std::string toolPath(const std::string& name);       // built command-line tool
// An empty temporary folder, unique per call, removed when the process's tests end unless one
// failed or AAM25D_KEEP_SCRATCH=1.
std::string makeScratchDir(const std::string& tag);
// AAM25D_TEST_QUICK=1 (scripts/test_sanitized.sh): the slowest tests run fewer trials, frames or
// angles, with the same pass criteria, so the instrumented suite fits in CI time.
bool quickMode();
int runCommand(const std::string& command,
               std::string* output = nullptr);  // exit code + stdout/err
// `s` as one word of a /bin/sh command line (single quotes; an embedded ' kept).
std::string shellQuoted(const std::string& s);
std::vector<uint8_t> fileBytes(const std::string& path);  // empty when unreadable
// Makes `path` once for all test processes: the first to take the lock `path`.lock runs
// `build` (which must leave `path` complete, e.g. by a rename) while the others wait for it;
// later calls find `path` and return at once. ctest runs every test in its own process, and
// tests that start together would otherwise each build the same fixture.
void buildOnce(const std::string& path, const std::function<void()>& build);
// Starts `args` (args[0]: the program's path) as a child process, its stdout and stderr to the
// file `log`, for tests that signal a running tool; waitStatus() reaps it.
int startProcess(const std::vector<std::string>& args, const std::string& log);
int waitStatus(int pid);  // the exit status as a shell reports it: the code, or 128 + signal

}  // namespace aam25d::test
