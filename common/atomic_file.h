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

}  // namespace aam25d
