#pragma once
// One 2D landmark set of one image, whatever file format it came from.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace aam25d {

struct Landmarks2D {
  std::vector<Eigen::Vector2d> points;  // pixel coordinates, OpenCV convention (0,0) = centre of top-left pixel
  std::string scheme;                   // e.g. "ibug68", "imm58"; empty when unknown
  std::string source;                   // file it was read from, for messages
  size_t size() const { return points.size(); }
};

// Names a landmark scheme from its point count where it is unambiguous ("ibug68", "imm58").
std::string schemeForCount(size_t count);

}  // namespace aam25d
