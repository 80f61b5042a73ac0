#include "common/texture_frame.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace aam25d {
namespace {

// Two triangles tiling the square (2,2)-(12,2)-(12,8)-(2,8).
TextureFrame squareFrame() {
  return makeTextureFrame({{2, 2}, {12, 2}, {12, 8}, {2, 8}}, {{0, 1, 2}, {0, 2, 3}}, 16, 11);
}

TEST(TextureFrame, CoversEveryPixelCentreOnce) {
  const TextureFrame f = squareFrame();
  EXPECT_EQ(f.pixelCount(), 11 * 7);  // x 2..12, y 2..8 inclusive
  for (int i = 0; i < f.pixelCount(); ++i)
    EXPECT_EQ(f.indexAt(f.pixels[i].x(), f.pixels[i].y()), i);
  EXPECT_EQ(f.indexAt(0, 0), -1);
  EXPECT_EQ(f.indexAt(13, 5), -1);
}

// Every pixel's weights combine its triangle's vertices into the pixel itself and sum to 1;
// returns the least weight.
double expectWeightsReproduceThePixels(const TextureFrame& f) {
  double least = 0;
  for (int i = 0; i < f.pixelCount(); ++i) {
    const Eigen::Vector3i& t = f.triangles[f.pixel_triangle[i]];
    const Eigen::Vector2d p = f.weights(0, i) * f.vertices[t[0]] +
                              f.weights(1, i) * f.vertices[t[1]] +
                              f.weights(2, i) * f.vertices[t[2]];
    EXPECT_LT((p - f.pixels[i].cast<double>()).norm(), 1e-12);
    EXPECT_NEAR(f.weights.col(i).sum(), 1.0, 1e-12);
    least = std::min(least, f.weights.col(i).minCoeff());
  }
  return least;
}

TEST(TextureFrame, BarycentricWeightsReproduceThePixel) {
  EXPECT_GE(expectWeightsReproduceThePixels(squareFrame()), -1e-9);
}

TEST(TextureFrame, VertexImagesAreTheWeights) {
  // dW/dx_k (figure 7): 1 at vertex k, falling to 0 at the opposite edges; the images of all
  // vertices sum to 1 at every pixel.
  const TextureFrame f = squareFrame();
  std::vector<double> sum(f.pixelCount(), 0.0);
  for (size_t k = 0; k < f.vertex_pixels.size(); ++k)
    for (const auto& [pixel, w] : f.vertex_pixels[k]) sum[pixel] += w;
  for (double s : sum) EXPECT_NEAR(s, 1.0, 1e-12);
  double at_vertex = 0;
  for (const auto& [pixel, w] : f.vertex_pixels[1])
    if (f.pixels[pixel] == Eigen::Vector2i(12, 2)) at_vertex = w;
  EXPECT_NEAR(at_vertex, 1.0, 1e-12);
}

// A vertex far outside the frame (3e9, beyond int) is clamped in double before the int cast
// (common/triangle_raster.h): the triangle still covers its pixels in the frame. The unclamped
// cast was undefined behaviour; here it produced INT_MIN and the triangle lost every pixel.
TEST(TextureFrame, TriangleWithAFarVertexKeepsItsPixelsInTheFrame) {
  const TextureFrame f = makeTextureFrame({{0, 0}, {3e9, 0}, {0, 10}}, {{0, 1, 2}}, 20, 10);
  EXPECT_EQ(f.pixelCount(), 20 * 10);  // x 0..19, y 0..9: all inside, y / 10 + x / 3e9 < 1
}

TEST(TextureFrame, LayoutHitsTheRequestedSize) {
  const std::vector<Eigen::Vector2d> cam = {{400, 300}, {600, 300}, {600, 550}, {400, 550}};
  const std::vector<Eigen::Vector3i> tris = {{0, 1, 2}, {0, 2, 3}};
  const BaseMeshGeometry g = layoutBaseMesh(cam, tris, 0, 20000);
  EXPECT_NEAR(static_cast<double>(g.pixels.size()), 20000.0, 0.03 * 20000);
  const BaseMeshGeometry w = layoutBaseMesh(cam, tris, 101);
  EXPECT_EQ(w.width, 101);
  for (size_t i = 0; i < cam.size(); ++i)
    EXPECT_LT((w.vertices[i] - (w.scale * cam[i] + w.offset)).norm(), 1e-12);
  EXPECT_THROW(layoutBaseMesh(cam, tris, 3), Error);
}

// The outline band: the square (2,2)-(12,8) in a 16x11 frame grown by 1.5 pixels. Every pixel
// within 1.5 of the square joins, its weights the affine map of its edge's triangle extended
// past the edge (they still reproduce the pixel and sum to 1; outside the square they are no
// longer all non-negative), and pixels farther off stay out.
TEST(TextureFrame, OutlineBandHoldsThePixelsNearTheOutline) {
  const TextureFrame f =
      makeTextureFrame({{2, 2}, {12, 2}, {12, 8}, {2, 8}}, {{0, 1, 2}, {0, 2, 3}}, 16, 11, 1.5);
  int outside = 0;
  for (int y = 0; y < 11; ++y)
    for (int x = 0; x < 16; ++x) {
      const double dx = std::max({2.0 - x, x - 12.0, 0.0}), dy = std::max({2.0 - y, y - 8.0, 0.0});
      const bool near = std::hypot(dx, dy) <= 1.5;
      EXPECT_EQ(f.indexAt(x, y) >= 0, near) << x << "," << y;
      outside += near && (dx > 0 || dy > 0);
    }
  EXPECT_EQ(f.pixelCount(), 11 * 7 + outside);
  EXPECT_EQ(outside, 2 * 11 + 2 * 7 + 4);  // one row or column per side, one pixel per corner
  EXPECT_LT(expectWeightsReproduceThePixels(f), -0.05);
  // The band pixel left of the square's left edge (x = 1, y = 5) belongs to the triangle with
  // that edge, (0, 2, 3).
  ASSERT_GE(f.indexAt(1, 5), 0);
  EXPECT_EQ(f.pixel_triangle[f.indexAt(1, 5)], 1);
  ASSERT_GE(f.indexAt(5, 1), 0);
  EXPECT_EQ(f.pixel_triangle[f.indexAt(5, 1)], 0);  // above the top edge: triangle (0, 1, 2)
}

// With a band the layout keeps the mesh and its band inside the frame and the pixel count near
// the target (the band's pixels counted in), and the band is the fraction of the mean shape's
// width asked for.
TEST(TextureFrame, LayoutWithABandHitsTheRequestedSize) {
  const std::vector<Eigen::Vector2d> cam = {{400, 300}, {600, 300}, {600, 550}, {400, 550}};
  const std::vector<Eigen::Vector3i> tris = {{0, 1, 2}, {0, 2, 3}};
  const BaseMeshGeometry g = layoutBaseMesh(cam, tris, 0, 20000, 0.1);
  EXPECT_NEAR(static_cast<double>(g.pixels.size()), 20000.0, 0.03 * 20000);
  EXPECT_NEAR(g.band, 0.1 * 200 * g.scale, 1e-9);
  const double inner = 200.0 * 250.0 * g.scale * g.scale;  // the square's own pixels, about
  EXPECT_GT(g.pixels.size(), 1.3 * inner);
  for (const Eigen::Vector2i& p : g.pixels) {
    EXPECT_GE(std::min(p.x(), p.y()), 0);
    EXPECT_LT(p.x(), g.width);
    EXPECT_LT(p.y(), g.height);
  }
  const BaseMeshGeometry w = layoutBaseMesh(cam, tris, 101, 0, 0.1);
  EXPECT_EQ(w.width, 101);
  EXPECT_THROW(layoutBaseMesh(cam, tris, 0, 20000, -0.1), Error);
  EXPECT_THROW(layoutBaseMesh(cam, tris, 0, 20000, 0.6), Error);
}

}  // namespace
}  // namespace aam25d
