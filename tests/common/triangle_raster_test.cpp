#include "common/triangle_raster.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "common/texture_frame.h"

namespace aam25d {
namespace {

using Pixels = std::vector<std::pair<int, int>>;

Pixels visited(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
               const RasterWindow& window, double tolerance = 1e-9) {
  Pixels out;
  rasteriseTriangle(a, b, c, window, tolerance, 1e-12, [&](int x, int y, const Eigen::Vector3d& w) {
    EXPECT_NEAR(w.sum(), 1.0, 1e-12);
    // The weights reproduce the pixel (eq. 9).
    const Eigen::Vector2d p = w[0] * a + w[1] * b + w[2] * c;
    EXPECT_NEAR(p.x(), x, 1e-9);
    EXPECT_NEAR(p.y(), y, 1e-9);
    out.emplace_back(x, y);
  });
  return out;
}

double area(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d u = b - a, v = c - a;
  return 0.5 * std::abs(u.x() * v.y() - u.y() * v.x());
}

// A large triangle holds about as many pixel centres as its area: within half its perimeter
// (plus one) for a triangle whose edges pass no lattice points exactly.
TEST(TriangleRaster, PixelCountFollowsTheArea) {
  const RasterWindow window{0, 0, 200, 200};
  const std::vector<std::array<Eigen::Vector2d, 3>> triangles = {
      {{{0.3, 0.2}, {180.7, 5.1}, {20.2, 160.9}}},
      {{{150.5, 150.25}, {10.1, 90.3}, {170.9, 2.7}}},
      {{{5.5, 5.5}, {50.1, 7.3}, {6.2, 50.7}}}};
  for (const auto& t : triangles) {
    const double perimeter = (t[1] - t[0]).norm() + (t[2] - t[1]).norm() + (t[0] - t[2]).norm();
    const double n = static_cast<double>(visited(t[0], t[1], t[2], window).size());
    EXPECT_NEAR(n, area(t[0], t[1], t[2]), perimeter / 2 + 1);
  }
  // Exactly: the right triangle (0,0), (10,0), (0,10) holds the 66 lattice points x + y <= 10.
  EXPECT_EQ(visited({0, 0}, {10, 0}, {0, 10}, window).size(), 66u);
  // Either winding.
  EXPECT_EQ(visited({0, 0}, {0, 10}, {10, 0}, window).size(), 66u);
}

// Two triangles sharing an edge: every pixel centre of the quad is visited, and only those on
// the shared edge are visited by both; the texture frame keeps each pixel once (the first
// triangle), so its pixel count is the quad's.
TEST(TriangleRaster, SharedEdgeMissesNoPixelAndOnlyTheEdgeIsVisitedTwice) {
  const std::vector<Eigen::Vector2d> v = {{1.5, 2.25}, {30.75, 4.5}, {28.25, 25.5}, {3.5, 20.0}};
  const RasterWindow window{0, 0, 40, 40};
  std::map<std::pair<int, int>, int> count;
  for (const auto& p : visited(v[0], v[1], v[2], window)) ++count[p];
  for (const auto& p : visited(v[0], v[2], v[3], window)) ++count[p];
  // The quad is convex: inside means on the inner side of its four edges.
  auto side = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
    const Eigen::Vector2d u = b - a, w = p - a;
    return (u.x() * w.y() - u.y() * w.x()) / u.norm();  // signed distance, > 0 inside here
  };
  int inside = 0;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      const Eigen::Vector2d p(x, y);
      bool in = true;
      for (int k = 0; k < 4; ++k) in = in && side(v[k], v[(k + 1) % 4], p) > 1e-6;
      const auto it = count.find(std::make_pair(x, y));
      const int n = it == count.end() ? 0 : it->second;
      if (in) {
        ++inside;
        EXPECT_GE(n, 1) << "missed pixel " << x << ", " << y;
      }
      if (n == 2) {
        EXPECT_LT(std::abs(side(v[0], v[2], p)), 1e-6)
            << "twice off the shared edge " << x << ", " << y;
      }
      EXPECT_LE(n, 2);
    }
  EXPECT_GT(inside, 400);
  const TextureFrame frame = makeTextureFrame(v, {{0, 1, 2}, {0, 2, 3}}, 40, 40);
  EXPECT_EQ(static_cast<size_t>(frame.pixelCount()), count.size());
}

// The clamp: a vertex far outside the window (fuzz finding 6: 2.8e9, beyond int) visits only the
// window's pixels; a non-finite vertex visits none.
TEST(TriangleRaster, HugeVertexIsClampedAndNonFiniteIsSkipped) {
  const RasterWindow window{-5, 10, 20, 15};
  const Pixels huge = visited({0, 12}, {2.8e9, 12}, {0, 3e9}, window);
  EXPECT_EQ(huge.size(), 15u * 13u);  // x in [0, 15), y in [12, 25)
  for (const auto& [x, y] : huge) {
    EXPECT_GE(x, -5);
    EXPECT_LT(x, 15);
    EXPECT_GE(y, 10);
    EXPECT_LT(y, 25);
  }
  EXPECT_TRUE(triangleBox({0, 0}, {1e300, 0}, {0, 1e300}, window).x1 == 14);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(visited({0, 12}, {nan, 12}, {0, 20}, window).empty());
  EXPECT_TRUE(visited({0, 12}, {inf, 12}, {0, 20}, window).empty());
  EXPECT_TRUE(triangleBox({0, 12}, {nan, 12}, {0, 20}, window).empty());
}

}  // namespace
}  // namespace aam25d
