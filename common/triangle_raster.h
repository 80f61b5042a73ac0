#pragma once
// The one triangle rasteriser: the texture frame (common/texture_frame.cpp), the robust fitter's
// occlusion depth buffer (fitter/internal/robust_weights.cpp) and the synthetic renderer
// (datasets/synthetic_render.cpp) all visit a triangle's pixels through it.
//
// A pixel is its integer centre (x, y). It is inside a triangle when its three barycentric
// weights are all >= -tolerance: edges and vertices belong to every triangle that has them (up
// to the tolerance), so a pixel on an edge shared by two triangles is visited by both, and the
// caller decides which keeps it (the texture frame: the first; the depth buffers: the nearest).
#include <Eigen/Core>
#include <cmath>

namespace aam25d {

// The pixels x0 <= x < x0 + width, y0 <= y < y0 + height.
struct RasterWindow {
  int x0 = 0, y0 = 0, width = 0, height = 0;
};

// Inclusive pixel range; empty when x1 < x0 or y1 < y0.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  bool empty() const { return x1 < x0 || y1 < y0; }
};

// The triangle's bounding box (floor of its minimum, ceil of its maximum) within the window. The
// clamp is done in double before the int cast, so a vertex far outside (fuzz finding 6: x at
// 2.8e9) cannot overflow it; a non-finite vertex gives an empty box.
PixelBox triangleBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                     const RasterWindow& window);

// Calls visit(x, y, w) for every pixel of `window` inside triangle (a, b, c), row by row, x
// increasing; w = (w0, w1, w2) are its barycentric weights (p = w0 a + w1 b + w2 c, eq. 9's
// (1 - alpha - beta, alpha, beta)). Skips a triangle with a non-finite vertex and one whose
// doubled signed area |det| is below min_det (degenerate).
template <typename Visit>
void rasteriseTriangle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                       const RasterWindow& window, double tolerance, double min_det,
                       Visit&& visit) {
  const Eigen::Vector2d u = b - a, v = c - a;
  const double det = u.x() * v.y() - u.y() * v.x();
  if (!std::isfinite(det) || std::abs(det) < min_det) return;
  const PixelBox box = triangleBox(a, b, c, window);
  for (int y = box.y0; y <= box.y1; ++y)
    for (int x = box.x0; x <= box.x1; ++x) {
      const Eigen::Vector2d w = Eigen::Vector2d(x, y) - a;
      const double alpha = (w.x() * v.y() - w.y() * v.x()) / det;
      const double beta = (u.x() * w.y() - u.y() * w.x()) / det;
      const double gamma = 1 - alpha - beta;
      if (alpha >= -tolerance && beta >= -tolerance && gamma >= -tolerance)
        visit(x, y, Eigen::Vector3d(gamma, alpha, beta));
    }
}

}  // namespace aam25d
