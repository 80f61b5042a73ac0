#include "builder/base_mesh.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace aam25d {
namespace {

double signedArea(const std::vector<Eigen::Vector2d>& p, const Eigen::Vector3i& t) {
  const Eigen::Vector2d a = p[t[1]] - p[t[0]], b = p[t[2]] - p[t[0]];
  return 0.5 * (a.x() * b.y() - a.y() * b.x());
}

TEST(BaseMesh, DelaunayCoversTheConvexHull) {
  // A 4x4 jittered grid: the triangles must tile the hull exactly (area check) and use every point.
  std::vector<Eigen::Vector2d> pts;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x)
      pts.emplace_back(10 * x + 0.3 * ((x * 7 + y * 3) % 5), 10 * y + 0.2 * ((x + y * 5) % 3));
  const auto tris = delaunayTriangles(pts);
  std::vector<cv::Point2f> cv_pts, hull;
  for (const auto& p : pts) cv_pts.emplace_back(p.x(), p.y());
  cv::convexHull(cv_pts, hull);
  EXPECT_EQ(tris.size(), 2 * pts.size() - 2 - hull.size());  // Euler, every point used
  double area = 0;
  for (const auto& t : tris) {
    EXPECT_GT(signedArea(pts, t), 0);  // consistent orientation
    area += signedArea(pts, t);
  }
  EXPECT_NEAR(area, cv::contourArea(hull), 1e-3);
}

TEST(BaseMesh, RefusesDegenerateInput) {
  EXPECT_THROW(delaunayTriangles({{0, 0}, {1, 1}, {2, 2}}), Error);
  EXPECT_THROW(delaunayTriangles({{0, 0}, {1, 0}, {0, 1}, {0, 1}}), Error);
}

}  // namespace
}  // namespace aam25d
