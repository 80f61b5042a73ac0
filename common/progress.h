#pragma once
// A one-line progress display for long steps (texture warping, PCA passes, batch fits). It
// redraws in place on a terminal; otherwise (logs, CI) it writes a line per tenth done (at most
// one every 2 s) and the last line.
#include <chrono>
#include <string>

namespace aam25d {

class ProgressLine {
 public:
  // quiet: nothing at all (aam25d-fit --quiet).
  explicit ProgressLine(std::string label, bool quiet = false);
  ~ProgressLine();
  void update(int done, int total);
  void finish();

 private:
  std::string label_;
  bool quiet_;
  bool terminal_;
  bool finished_ = false;
  int last_done_ = -1, last_total_ = 0;
  int last_tenth_ = 0;  // not a terminal: the last tenth written
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace aam25d
