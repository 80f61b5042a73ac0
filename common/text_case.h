#pragma once
// ASCII case folding of file names, extensions and keywords (bytes above 127 are kept).

#include <algorithm>
#include <cctype>
#include <string>

namespace aam25d {

inline std::string lowerCase(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

inline std::string upperCase(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return s;
}

}  // namespace aam25d
