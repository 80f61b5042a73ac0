#pragma once
// Checks a calibration file's text before OpenCV 4.6's FileStorage parses it: inputs found by
// fuzzing (tests/fuzz/fuzz_calib_yaml) crash or hang that parser, so they are refused first.

#include <string>

namespace aam25d {

// Throws Error(path, ...) when `text` would crash or hang OpenCV's parser:
// - NUL bytes (the XML parser dereferences NULL);
// - a YAML file (OpenCV reads a file as YAML when it starts with "%YAML") that is not one
//   document whose top-level keys start at column 0. When the first document ends (a "..." line,
//   or a line indented less than its first key), OpenCV skips three characters and looks for the
//   next "---"; a '-' that does not start "---" makes it loop forever. A document whose keys are
//   at column 0 cannot be closed by indentation, and without "..."/"---" lines it cannot be
//   followed by another one. OpenCV writes every file this way.
void checkCalibrationText(const std::string& path, const std::string& text);

}  // namespace aam25d
