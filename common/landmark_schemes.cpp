#include "common/landmark_schemes.h"

#include <numeric>

namespace aam25d {
namespace {

std::vector<int> range(int first, int last) {  // first..last inclusive
  std::vector<int> r(last - first + 1);
  std::iota(r.begin(), r.end(), first);
  return r;
}

}  // namespace

const std::vector<LandmarkScheme>& landmarkSchemes() {
  static const std::vector<LandmarkScheme> schemes = {
      // iBUG 68 (300-W): jaw 0-16, brows 17-26, nose 27-35, eyes 36-41 and 42-47, mouth 48-67.
      {"ibug68", 68, range(0, 16), {range(36, 41), range(42, 47)}},
      // IMM 58 (checked on drawn .dat files): jaw 0-12, 8-point eye outlines 21-28 (the face's
      // right eye) and 13-20.
      {"imm58", 58, range(0, 12), {range(21, 28), range(13, 20)}},
  };
  return schemes;
}

const LandmarkScheme* findLandmarkScheme(const std::string& name, size_t count) {
  for (const LandmarkScheme& s : landmarkSchemes())
    if (s.name == name && s.count == count) return &s;
  return nullptr;
}

}  // namespace aam25d
