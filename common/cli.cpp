#include "common/cli.h"

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/model_file.h"
#include "common/version.h"

namespace aam25d {

ArgList::ArgList(int argc, char** argv) : args_(argv, argv + argc) {}

std::string ArgList::next() {
  if (empty()) throw UsageError("missing argument");
  return args_[pos_++];
}

std::string ArgList::value(const std::string& flag) {
  if (empty()) throw UsageError(flag + " needs a value");
  return args_[pos_++];
}

double ArgList::number(const std::string& flag) {
  const std::string v = value(flag);
  try {
    size_t used = 0;
    const double d = std::stod(v, &used);
    if (used != v.size() || !std::isfinite(d)) throw std::invalid_argument(v);
    return d;
  } catch (const std::exception&) {
    throw UsageError(flag + " expects a number, got '" + v + "'");
  }
}

int ArgList::integer(const std::string& flag) {
  const double d = number(flag);
  if (d != std::floor(d) || std::abs(d) > 1e9) throw UsageError(flag + " expects an integer");
  return static_cast<int>(d);
}

std::vector<std::string> ArgList::values(const std::string& flag, size_t min_count) {
  std::vector<std::string> out;
  while (!empty() && peek().rfind("--", 0) != 0 && peek() != "-o") out.push_back(next());
  if (out.size() < min_count)
    throw UsageError(flag + " needs at least " + std::to_string(min_count) + " values");
  return out;
}

void prepareToolProcess() {
  std::signal(SIGXFSZ, SIG_IGN);
  removeTemporariesOnInterrupt();
}

void exitOnVersionFlag(const char* tool, int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) != "--version") continue;
    std::printf(
        "%s (aam25d) %s\n"
        "model files: format %u.%u written, %u.0 to %u.%u read\n"
        "calibration files: OpenCV FileStorage YAML (K1 D1 R1 T1 ... image_size)\n",
        tool, kToolVersion, unsigned(kModelFormatMajor), unsigned(kModelFormatMinor),
        unsigned(kModelFormatMajor), unsigned(kModelFormatMajor), unsigned(kModelFormatMinor));
    std::exit(0);
  }
}

int runTool(const std::string& tool, const std::string& usage, const std::function<int()>& body) {
  prepareToolProcess();
  try {
    return body();
  } catch (const Interrupted& e) {
    // The run's destructors have removed what it had not finished; end as the signal would.
    std::cerr << tool << ": interrupted; finished outputs are kept, unfinished ones removed\n";
    std::signal(e.signal, SIG_DFL);
    std::raise(e.signal);
    return 128 + e.signal;
  } catch (const UsageError& e) {
    std::cerr << tool << ": " << e.what() << "\n" << usage;
    return 2;
  } catch (const Error& e) {
    std::cerr << tool << ": error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << tool << ": error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace aam25d
