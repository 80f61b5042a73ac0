#pragma once
// The text of a calibration file as OpenCV's FileStorage will parse it: read whole (gunzipped for
// a .gz file, as OpenCV would), bounded in size, and checked by checkCalibrationText, so that the
// text that was checked is the text that is parsed.

#include <cstddef>
#include <string>

namespace aam25d {

// A rig of many cameras is a few kB; anything near this is not a calibration file.
constexpr size_t kMaxCalibrationTextBytes = size_t(64) << 20;

// Throws Error(path, ...) when the file cannot be read, its gzip data is corrupt or truncated,
// its text exceeds kMaxCalibrationTextBytes, or checkCalibrationText refuses it.
std::string readCalibrationText(const std::string& path);

// Whether `path` names a gzip file (ends in .gz), as OpenCV decides it.
bool isGzipPath(const std::string& path);

// `text` as a gzip file (what OpenCV writes for a .gz name), for writing a .gz calibration.
std::string gzipText(const std::string& text);

}  // namespace aam25d
