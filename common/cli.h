#pragma once
// The small shared command-line layer of the tools: argument access with clear usage errors,
// and the top-level exception-to-exit-code policy (1: bad input or failure, 2: usage).
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace aam25d {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ArgList {
 public:
  ArgList(int argc, char** argv);
  bool empty() const { return pos_ >= args_.size(); }
  const std::string& peek() const { return args_[pos_]; }
  std::string next();                          // the next argument
  std::string value(const std::string& flag);  // the value following `flag`
  double number(const std::string& flag);
  int integer(const std::string& flag);
  // Values up to the next argument starting with "--" (at least `min_count`).
  std::vector<std::string> values(const std::string& flag, size_t min_count);

 private:
  std::vector<std::string> args_;
  size_t pos_ = 1;
};

// What every tool does first (runTool calls it): a write beyond `ulimit -f` fails with EFBIG and
// is reported instead of SIGXFSZ killing the process; SIGINT/SIGTERM/SIGHUP remove the temporary
// files of the atomic writes in progress before the process ends by that signal.
void prepareToolProcess();

// `--version` anywhere among the arguments: prints the tool's and aam25d's version and the file
// formats it reads and writes to stdout, and exits 0. Every tool's main calls it first.
void exitOnVersionFlag(const char* tool, int argc, char** argv);

// Runs body(); prints errors as "<tool>: error: ..." and maps them to exit codes.
int runTool(const std::string& tool, const std::string& usage, const std::function<int()>& body);

}  // namespace aam25d
