#include "common/texture_frame.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/triangle_raster.h"

namespace aam25d {

namespace {

double triangleArea(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d u = b - a, v = c - a;
  return 0.5 * std::abs(u.x() * v.y() - u.y() * v.x());
}

}  // namespace

TextureFrame makeTextureFrame(const std::vector<Eigen::Vector2d>& vertices,
                              const std::vector<Eigen::Vector3i>& triangles, int width,
                              int height) {
  if (width <= 0 || height <= 0 || static_cast<long>(width) * height > 50'000'000L)
    throw Error("texture frame size " + std::to_string(width) + "x" + std::to_string(height) +
                " is invalid");
  TextureFrame f;
  f.width = width;
  f.height = height;
  f.vertices = vertices;
  f.triangles = triangles;
  f.index.assign(static_cast<size_t>(width) * height, -1);
  std::vector<int> tri_of(f.index.size(), -1);
  std::vector<Eigen::Vector2d> bary(f.index.size());  // (alpha, beta) of eq. 9
  const RasterWindow window{0, 0, width, height};
  for (size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector2d& a = vertices.at(triangles[t][0]);
    const Eigen::Vector2d& b = vertices.at(triangles[t][1]);
    const Eigen::Vector2d& c = vertices.at(triangles[t][2]);
    rasteriseTriangle(a, b, c, window, 1e-9, 1e-12, [&](int x, int y, const Eigen::Vector3d& w) {
      const size_t k = static_cast<size_t>(y) * width + x;
      if (tri_of[k] >= 0) return;  // an edge pixel keeps the first triangle
      tri_of[k] = static_cast<int>(t);
      bary[k] = w.tail<2>();
    });
  }
  // Row-major pixel order, so images are read and written in memory order.
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const size_t k = static_cast<size_t>(y) * width + x;
      if (tri_of[k] < 0) continue;
      f.index[k] = static_cast<int>(f.pixels.size());
      f.pixels.emplace_back(x, y);
      f.pixel_triangle.push_back(tri_of[k]);
    }
  f.weights.resize(3, f.pixels.size());
  f.vertex_pixels.assign(vertices.size(), {});
  for (size_t i = 0; i < f.pixels.size(); ++i) {
    const size_t k = static_cast<size_t>(f.pixels[i].y()) * width + f.pixels[i].x();
    const double alpha = bary[k].x(), beta = bary[k].y();
    f.weights.col(i) = Eigen::Vector3d(1 - alpha - beta, alpha, beta);
    const Eigen::Vector3i& t = triangles[f.pixel_triangle[i]];
    for (int j = 0; j < 3; ++j)
      f.vertex_pixels[t[j]].emplace_back(static_cast<int>(i), f.weights(j, i));
  }
  return f;
}

BaseMeshGeometry layoutBaseMesh(const std::vector<Eigen::Vector2d>& s0p_camera,
                                const std::vector<Eigen::Vector3i>& triangles, int mesh_width,
                                int target_pixels, int margin) {
  if (s0p_camera.size() < 3 || triangles.empty())
    throw Error("the base mesh needs at least one triangle");
  Eigen::Vector2d lo = s0p_camera[0], hi = s0p_camera[0];
  for (const auto& p : s0p_camera) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector2d extent = hi - lo;
  if (!(extent.minCoeff() > 0)) throw Error("the projected mean shape is degenerate");
  double scale;
  if (mesh_width > 0) {
    if (mesh_width <= 2 * margin + 2) throw Error("--mesh-width is too small");
    scale = (mesh_width - 2 * margin - 1) / extent.x();
  } else {
    double area = 0;
    for (const auto& t : triangles)
      area += triangleArea(s0p_camera[t[0]], s0p_camera[t[1]], s0p_camera[t[2]]);
    if (!(area > 0)) throw Error("the base mesh has no area");
    scale = std::sqrt(target_pixels / area);
  }
  BaseMeshGeometry g;
  g.scale = scale;
  g.offset = Eigen::Vector2d::Constant(margin) - scale * lo;
  g.width = static_cast<int>(std::ceil(scale * extent.x())) + 2 * margin + 1;
  g.height = static_cast<int>(std::ceil(scale * extent.y())) + 2 * margin + 1;
  for (const auto& p : s0p_camera) g.vertices.push_back(scale * p + g.offset);
  const TextureFrame frame = makeTextureFrame(g.vertices, triangles, g.width, g.height);
  g.pixels = frame.pixels;
  return g;
}

TextureFrame textureFrameOf(const Model& model) {
  const BaseMeshGeometry& g = model.base_mesh;
  if (g.empty()) throw Error("the model has no base mesh (a shape-only model)");
  TextureFrame f = makeTextureFrame(g.vertices, model.triangles, g.width, g.height);
  if (f.pixels != g.pixels)
    throw Error("the model's stored base mesh pixels disagree with its vertices and triangles");
  return f;
}

}  // namespace aam25d
