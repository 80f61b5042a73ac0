#pragma once
// One exception type for bad input and failed steps. Tools catch it at the top, print what() and
// exit non-zero; the message always names the file (when there is one) and the problem.
#include <stdexcept>
#include <string>

namespace aam25d {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
  Error(const std::string& path, const std::string& problem)
      : std::runtime_error("'" + path + "': " + problem) {}
};

}  // namespace aam25d
