#pragma once
// One 2D landmark set of one image, whatever file format it came from.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace aam25d {

struct Landmarks2D {
  std::vector<Eigen::Vector2d>
      points;          // pixel coordinates, OpenCV convention (0,0) = centre of top-left pixel
  std::string scheme;  // e.g. "ibug68", "imm58"; empty when unknown
  std::string source;  // file it was read from, for messages
  size_t size() const { return points.size(); }
};

// Names a landmark scheme from its point count where it is unambiguous ("ibug68", "imm58").
std::string schemeForCount(size_t count);

}  // namespace aam25d

namespace aam25d {

// Landmark indices (0-based) of the left and right eye outlines in a known scheme, for the
// inter-pupillary distance; empty when the scheme has none we know.
std::vector<std::vector<int>> eyeLandmarkGroups(const std::string& scheme, size_t count);

}  // namespace aam25d
