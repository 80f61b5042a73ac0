#include "common/landmarks.h"

namespace aam25d {

std::string schemeForCount(size_t count) {
  switch (count) {
    case 68:
      return "ibug68";
    case 58:
      return "imm58";
    default:
      return "custom" + std::to_string(count);
  }
}

}  // namespace aam25d

namespace aam25d {

std::vector<std::vector<int>> eyeLandmarkGroups(const std::string& scheme, size_t count) {
  if (scheme == "ibug68" && count == 68)
    return {{36, 37, 38, 39, 40, 41}, {42, 43, 44, 45, 46, 47}};
  return {};
}

}  // namespace aam25d
