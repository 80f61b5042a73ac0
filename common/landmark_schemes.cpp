#include "common/landmark_schemes.h"

#include <numeric>

namespace aam25d {
namespace {

std::vector<int> range(int first, int last) {  // first..last inclusive
  std::vector<int> r(last - first + 1);
  std::iota(r.begin(), r.end(), first);
  return r;
}

std::vector<std::pair<int, int>> identity(int count) {
  std::vector<std::pair<int, int>> r;
  for (int i = 0; i < count; ++i) r.emplace_back(i, i);
  return r;
}

}  // namespace

const std::vector<LandmarkScheme>& landmarkSchemes() {
  static const std::vector<LandmarkScheme> schemes = {
      // iBUG 68 (300-W): jaw 0-16, brows 17-26, nose 27-35, eyes 36-41 and 42-47, mouth 48-67.
      {"ibug68", 68, range(0, 16), {range(36, 41), range(42, 47)}, identity(68)},
      // IMM 58 (checked on drawn .dat files): jaw 0-12, 8-point eye outlines 21-28 (the face's
      // right eye) and 13-20.
      // Shared with iBUG-68: the eye corners (outer and inner, right then left eye), the mouth
      // corners, the outer lip centres (upper, lower), the subnasale and the chin. Checked on
      // the 180 IMM images against dlib's points: each IMM point here is the nearest to its
      // iBUG point in the median (2.2-5.4 px, dlib's own error included).
      {"imm58",
       58,
       range(0, 12),
       {range(21, 28), range(13, 20)},
       {{21, 36},
        {25, 39},
        {17, 42},
        {13, 45},
        {39, 48},
        {43, 54},
        {41, 51},
        {45, 57},
        {52, 33},
        {6, 8}}},
  };
  return schemes;
}

const LandmarkScheme* findLandmarkScheme(const std::string& name, size_t count) {
  for (const LandmarkScheme& s : landmarkSchemes())
    if (s.name == name && s.count == count) return &s;
  return nullptr;
}

std::vector<std::pair<int, int>> sharedWithIbug68(const std::string& name, size_t count) {
  const LandmarkScheme* s = findLandmarkScheme(name, count);
  return s ? s->ibug68_shared : std::vector<std::pair<int, int>>{};
}

}  // namespace aam25d
