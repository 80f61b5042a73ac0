#include "common/progress.h"

#include <unistd.h>

#include <cstdio>

namespace aam25d {

ProgressLine::ProgressLine(std::string label)
    : label_(std::move(label)),
      terminal_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressLine::~ProgressLine() {
  if (last_done_ >= 0) finish();
}

void ProgressLine::update(int done, int total) {
  last_done_ = done;
  last_total_ = total;
  if (!terminal_) return;
  const auto now = std::chrono::steady_clock::now();
  if (done != total && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  const int width = 30;
  const int filled = total > 0 ? width * done / total : width;
  std::fprintf(stderr, "\r%s [%s%s] %d/%d", label_.c_str(), std::string(filled, '#').c_str(),
               std::string(width - filled, ' ').c_str(), done, total);
  std::fflush(stderr);
}

void ProgressLine::finish() {
  if (finished_) return;
  finished_ = true;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "%s%s: %d/%d done in %.1f s\n", terminal_ ? "\r\033[K" : "", label_.c_str(),
               last_done_, last_total_, s);
}

}  // namespace aam25d
