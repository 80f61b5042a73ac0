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
  // IMM 58 (checked on drawn .dat files): 8-point outlines, the face's right eye (image left of
  // a frontal view) first, as for ibug68.
  if (scheme == "imm58" && count == 58)
    return {{21, 22, 23, 24, 25, 26, 27, 28}, {13, 14, 15, 16, 17, 18, 19, 20}};
  return {};
}

}  // namespace aam25d
