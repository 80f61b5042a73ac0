#pragma once
// Outputs are written to a temporary file beside the target and renamed into place, so a crash,
// a full disk or a kill never leaves a half-written file at the target path.
#include <functional>
#include <ostream>
#include <string>

namespace aam25d {

// Calls write(stream) on a temporary file in the target's folder, flushes and fsyncs it, then
// renames it onto `path`. On any failure the temporary is removed and an Error naming `path` is
// thrown; the target keeps its previous content.
void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

// Same for producers that can only write to a path (e.g. cv::imwrite, cv::FileStorage): `write`
// receives the temporary path, which keeps the target's extension.
void writePathAtomically(const std::string& path,
                         const std::function<void(const std::string& tmp_path)>& write);

// Installs SIGINT/SIGTERM/SIGHUP handlers that unlink the temporary files of the atomic writes in
// progress and then end the process by the same signal (exit status 128 + signal), so an
// interrupted tool leaves neither a partial target nor a temporary beside it. Async-signal-safe.
void removeTemporariesOnInterrupt();

// A run stopped by a deferred SIGINT/SIGTERM/SIGHUP (below), thrown by throwIfInterrupted(). Not
// an std::exception on purpose: no handler of one failed input may take it for that input's
// error and go on. runTool() catches it and ends the process by the same signal.
struct Interrupted {
  int signal;
};

// For tools made of many short steps (aam25d-fit: one image or video frame per step). From now on
// the first signal only marks the run as interrupted, and throwIfInterrupted(), called between
// steps, throws Interrupted, so that the destructors remove what the run had not finished (a
// video's pending landmark folder, an output folder still empty). A second signal ends the
// process at once, temporaries removed, as without deferral.
void deferInterrupts();
void throwIfInterrupted();

}  // namespace aam25d
