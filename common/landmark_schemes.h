#pragma once
// The landmark schemes we know, as one table (eos' share/ibug_to_sfm.txt + ContourLandmarks is
// the model): each row names a scheme, its point count, the points on the occluding contour and
// the eye outlines. schemeForCount, eyeLandmarkGroups (common/landmarks.h) and contourLandmarks
// (builder/contour_landmarks.h) read it; a new scheme is one more row.
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace aam25d {

struct LandmarkScheme {
  std::string name;  // as landmark and model files store it, e.g. "ibug68"
  size_t count = 0;  // points
  // 0-based indices of the points on the occluding contour (the jaw line): they slide along the
  // silhouette between views instead of marking fixed points of the face.
  std::vector<int> contour;
  // 0-based eye outlines, the face's right eye (image left of a frontal view) first.
  std::vector<std::vector<int>> eyes;
  // The points that mark what an iBUG-68 point marks: (this scheme's index, iBUG-68 index),
  // 0-based. Lets a model of this scheme start from dlib's 68 points (aam25d-fit --init dlib).
  std::vector<std::pair<int, int>> ibug68_shared;
};

// Every known scheme (iBUG 68, IMM 58), one row each.
const std::vector<LandmarkScheme>& landmarkSchemes();

// The row of `name` with `count` points; nullptr when there is none.
const LandmarkScheme* findLandmarkScheme(const std::string& name, size_t count);

// The scheme's points shared with iBUG-68 (LandmarkScheme::ibug68_shared); empty for a scheme
// the table does not know.
std::vector<std::pair<int, int>> sharedWithIbug68(const std::string& name, size_t count);

}  // namespace aam25d
