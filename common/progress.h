#pragma once
// A one-line progress display for long steps (texture warping, PCA passes, batch fits). It
// redraws in place on a terminal and stays quiet otherwise (logs, CI), apart from the last line.
#include <chrono>
#include <string>

namespace aam25d {

class ProgressLine {
 public:
  explicit ProgressLine(std::string label);
  ~ProgressLine();
  void update(int done, int total);
  void finish();

 private:
  std::string label_;
  bool terminal_;
  bool finished_ = false;
  int last_done_ = -1, last_total_ = 0;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace aam25d
