#include "fitter/internal/robust_weights.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/triangle_raster.h"

namespace aam25d {

std::vector<char> visibleTriangles(const TextureFrame& frame,
                                   const std::vector<Eigen::Vector2d>& image_vertices,
                                   const std::vector<double>& base_orientation) {
  std::vector<char> visible(frame.triangles.size(), 1);
  for (size_t t = 0; t < frame.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = frame.triangles[t];
    const Eigen::Vector2d e1 = image_vertices[tri[1]] - image_vertices[tri[0]];
    const Eigen::Vector2d e2 = image_vertices[tri[2]] - image_vertices[tri[0]];
    const double area = e1.x() * e2.y() - e1.y() * e2.x();
    visible[t] = area * base_orientation[t] > 0;
  }
  return visible;
}

void hideOccludedPixels(const TextureFrame& frame,
                        const std::vector<Eigen::Vector2d>& image_vertices,
                        const std::vector<double>& vertex_depth,
                        const std::vector<char>& visible_triangles,
                        const Eigen::Matrix2Xd& positions, double tolerance_mm, int image_width,
                        int image_height, std::vector<char>* pixel_visible) {
  Eigen::Vector2d lo = image_vertices[0], hi = image_vertices[0];
  for (const auto& p : image_vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Clip to the image (one pixel of margin): a mesh blown up far beyond it must not cost a
  // buffer and a rasterisation of its own size (found by fuzzing: 40-90 s for one fit).
  lo = lo.cwiseMax(Eigen::Vector2d(-1, -1));
  hi = hi.cwiseMin(Eigen::Vector2d(image_width, image_height));
  if (!lo.allFinite() || !hi.allFinite() || lo.x() > hi.x() || lo.y() > hi.y()) return;
  const int x0 = static_cast<int>(std::floor(lo.x())), y0 = static_cast<int>(std::floor(lo.y()));
  const int w = static_cast<int>(std::ceil(hi.x())) - x0 + 2;
  const int h = static_cast<int>(std::ceil(hi.y())) - y0 + 2;
  if (w <= 0 || h <= 0 || static_cast<long>(w) * h > 40'000'000L) return;
  std::vector<float> depth(static_cast<size_t>(w) * h, std::numeric_limits<float>::infinity());
  const RasterWindow window{x0, y0, w, h};
  for (size_t t = 0; t < frame.triangles.size(); ++t) {
    if (!visible_triangles[t]) continue;
    const Eigen::Vector3i& tri = frame.triangles[t];
    // The rasteriser clamps the bounding box in double before the int cast (a vertex far outside,
    // found by fuzzing at x = 2.8e9, overflowed it) and skips non-finite triangles.
    rasteriseTriangle(image_vertices[tri[0]], image_vertices[tri[1]], image_vertices[tri[2]],
                      window, 1e-6, 1e-9, [&](int x, int y, const Eigen::Vector3d& l) {
                        const float z = static_cast<float>(l[0] * vertex_depth[tri[0]] +
                                                           l[1] * vertex_depth[tri[1]] +
                                                           l[2] * vertex_depth[tri[2]]);
                        float& d = depth[static_cast<size_t>(y - y0) * w + (x - x0)];
                        d = std::min(d, z);
                      });
  }
  for (int i = 0; i < frame.pixelCount(); ++i) {
    if (!(*pixel_visible)[i]) continue;
    const Eigen::Vector3i& tri = frame.triangles[frame.pixel_triangle[i]];
    const double z = frame.weights(0, i) * vertex_depth[tri[0]] +
                     frame.weights(1, i) * vertex_depth[tri[1]] +
                     frame.weights(2, i) * vertex_depth[tri[2]];
    const int x = static_cast<int>(std::lround(positions(0, i))) - x0;
    const int y = static_cast<int>(std::lround(positions(1, i))) - y0;
    if (x < 0 || y < 0 || x >= w || y >= h) continue;
    if (z > depth[static_cast<size_t>(y) * w + x] + tolerance_mm) (*pixel_visible)[i] = 0;
  }
}

float fractionThreshold(const Eigen::VectorXf& error, const std::vector<char>& pixel_visible,
                        double fraction) {
  std::vector<float> mags;
  mags.reserve(error.size());
  for (Eigen::Index i = 0; i < error.size(); ++i)
    if (pixel_visible[i]) mags.push_back(std::abs(error[i]));
  if (mags.empty()) return 0.f;
  const double keep = std::clamp(1.0 - fraction, 0.0, 1.0);
  const size_t k = std::min(mags.size() - 1, static_cast<size_t>(keep * (mags.size() - 1) + 0.5));
  std::nth_element(mags.begin(), mags.begin() + k, mags.end());
  return mags[k];
}

RobustWeights talwarWeights(const Eigen::VectorXf& error, const std::vector<char>& pixel_visible,
                            float sigma, const Eigen::VectorXf& per_pixel_sigma) {
  RobustWeights r;
  r.weights.resize(error.size());
  const bool per_pixel = per_pixel_sigma.size() == error.size();
  for (Eigen::Index i = 0; i < error.size(); ++i) {
    const float s = per_pixel ? per_pixel_sigma[i] : sigma;
    const bool inlier = pixel_visible[i] && std::abs(error[i]) <= s;
    r.weights[i] = inlier ? 1.f : 0.f;
    if (!inlier) r.outliers.push_back(static_cast<int>(i));
  }
  return r;
}

}  // namespace aam25d
