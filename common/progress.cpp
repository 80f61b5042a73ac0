#include "common/progress.h"

#include <unistd.h>

#include <cstdio>

namespace aam25d {

ProgressLine::ProgressLine(std::string label, bool quiet)
    : label_(std::move(label)),
      quiet_(quiet),
      terminal_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressLine::~ProgressLine() {
  if (last_done_ >= 0) finish();
}

void ProgressLine::update(int done, int total) {
  last_done_ = done;
  last_total_ = total;
  if (quiet_) return;
  if (!terminal_) {
    // A log (CI, 2> file): a line per tenth done, at most one every 2 s, not a redraw per item.
    const int tenth = total > 0 ? 10 * done / total : 0;
    const auto now = std::chrono::steady_clock::now();
    if (tenth > last_tenth_ && done < total && now - last_draw_ >= std::chrono::seconds(2)) {
      last_tenth_ = tenth;
      last_draw_ = now;
      std::fprintf(stderr, "%s: %d/%d (%d %%)\n", label_.c_str(), done, total, 10 * tenth);
    }
    return;
  }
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
  if (quiet_) return;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "%s%s: %d/%d done in %.1f s\n", terminal_ ? "\r\033[K" : "", label_.c_str(),
               last_done_, last_total_, s);
}

}  // namespace aam25d
