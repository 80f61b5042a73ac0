#include "calib/opencv_text_check.h"

#include <cstddef>

#include "common/error.h"

namespace aam25d {

namespace {

bool startsWith(const std::string& s, std::size_t at, const char* prefix) {
  return s.compare(at, std::char_traits<char>::length(prefix), prefix) == 0;
}

// The line [begin, end) holds nothing but spaces and an optional comment from `from` on.
bool blankFrom(const std::string& text, std::size_t from, std::size_t end) {
  for (std::size_t i = from; i < end; ++i) {
    if (text[i] == '#') return true;
    if (text[i] != ' ' && text[i] != '\t' && text[i] != '\r') return false;
  }
  return true;
}

void checkYamlStructure(const std::string& path, const std::string& text) {
  bool in_content = false;
  int line_number = 0;
  for (std::size_t begin = 0; begin < text.size();) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    ++line_number;
    const std::string where = " (line " + std::to_string(line_number) + ")";
    if (!in_content) {
      if (blankFrom(text, begin, end) || text[begin] == '%') {
        // blank, comment or directive line before the document
      } else if (startsWith(text, begin, "---")) {
        if (!blankFrom(text, begin + 3, end))
          throw Error(path,
                      "YAML content on the '---' line is not supported; start the keys on "
                      "the next line, at column 0" +
                          where);
      } else if (text[begin] == ' ' || text[begin] == '\t') {
        throw Error(path, "YAML top-level keys must start at column 0" + where);
      } else {
        in_content = true;
      }
    } else if (startsWith(text, begin, "---") || startsWith(text, begin, "...")) {
      throw Error(path,
                  "holds more than one YAML document (a '---' or '...' line); a "
                  "calibration file is one document" +
                      where);
    }
    begin = end + 1;
  }
}

}  // namespace

void checkCalibrationText(const std::string& path, const std::string& text) {
  if (text.find('\0') != std::string::npos)
    throw Error(path, "not a YAML/XML text file (it holds NUL bytes)");
  if (startsWith(text, 0, "%YAML")) checkYamlStructure(path, text);
}

}  // namespace aam25d
