#include "common/triangle_raster.h"

#include <algorithm>

namespace aam25d {

PixelBox triangleBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                     const RasterWindow& window) {
  PixelBox box;
  if (!a.allFinite() || !b.allFinite() || !c.allFinite()) return box;
  auto clamped = [](double v, int lo, int hi) {
    return static_cast<int>(std::clamp(v, static_cast<double>(lo), static_cast<double>(hi)));
  };
  const int x_end = window.x0 + window.width, y_end = window.y0 + window.height;
  box.x0 = clamped(std::floor(std::min({a.x(), b.x(), c.x()})), window.x0, x_end);
  box.x1 = clamped(std::ceil(std::max({a.x(), b.x(), c.x()})), window.x0 - 1, x_end - 1);
  box.y0 = clamped(std::floor(std::min({a.y(), b.y(), c.y()})), window.y0, y_end);
  box.y1 = clamped(std::ceil(std::max({a.y(), b.y(), c.y()})), window.y0 - 1, y_end - 1);
  return box;
}

}  // namespace aam25d
