#include "common/landmarks.h"

#include "common/landmark_schemes.h"

namespace aam25d {

std::string schemeForCount(size_t count) {
  const LandmarkScheme* match = nullptr;
  for (const LandmarkScheme& s : landmarkSchemes())
    if (s.count == count) {
      if (match) return "custom" + std::to_string(count);  // two schemes of this count
      match = &s;
    }
  return match ? match->name : "custom" + std::to_string(count);
}

std::vector<std::vector<int>> eyeLandmarkGroups(const std::string& scheme, size_t count) {
  const LandmarkScheme* s = findLandmarkScheme(scheme, count);
  return s ? s->eyes : std::vector<std::vector<int>>{};
}

}  // namespace aam25d
