#pragma once
// The projected base mesh s0p: Delaunay triangulation (CGAL) of the projected mean shape over its
// convex hull (paper section 2.4).
#include <Eigen/Core>
#include <vector>

namespace aam25d {

// Triangles (vertex indices, counter-clockwise in image coordinates) of the Delaunay
// triangulation of the points. Throws if fewer than 3 distinct, non-collinear points.
std::vector<Eigen::Vector3i> delaunayTriangles(const std::vector<Eigen::Vector2d>& points);

}  // namespace aam25d
