#include "common/texture_frame.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "common/error.h"
#include "common/triangle_raster.h"

namespace aam25d {

namespace {

double triangleArea(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d u = b - a, v = c - a;
  return 0.5 * std::abs(u.x() * v.y() - u.y() * v.x());
}

// Distance from p to the segment ab.
double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// Assigns the frame's pixels outside the mesh within `band` of its outline (makeTextureFrame).
void addOutlineBand(const std::vector<Eigen::Vector2d>& vertices,
                    const std::vector<Eigen::Vector3i>& triangles, int width, int height,
                    double band, std::vector<int>* tri_of, std::vector<Eigen::Vector2d>* bary) {
  const auto outline = outlineEdges(triangles);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const size_t k = static_cast<size_t>(y) * width + x;
      if ((*tri_of)[k] >= 0) continue;
      const Eigen::Vector2d p(x, y);
      double best = std::numeric_limits<double>::infinity();
      int best_triangle = -1;
      for (const auto& [ends, t] : outline) {  // the first nearest edge on a tie
        const double d = segmentDistance(p, vertices[ends[0]], vertices[ends[1]]);
        if (d < best) best = d, best_triangle = t;
      }
      if (best_triangle < 0 || best > band) continue;
      const Eigen::Vector3i& t = triangles[best_triangle];
      if (!affineCoordinates(vertices[t[0]], vertices[t[1]], vertices[t[2]], p, &(*bary)[k]))
        continue;
      (*tri_of)[k] = best_triangle;
    }
}

}  // namespace

bool affineCoordinates(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                       const Eigen::Vector2d& p, Eigen::Vector2d* alpha_beta) {
  Eigen::Matrix2d edges;
  edges << b - a, c - a;
  if (!(std::abs(edges.determinant()) > 1e-12)) return false;
  *alpha_beta = edges.inverse() * (p - a);
  return true;
}

std::vector<std::pair<Eigen::Vector2i, int>> outlineEdges(
    const std::vector<Eigen::Vector3i>& triangles) {
  std::map<std::pair<int, int>, std::pair<int, int>> edges;  // (lo, hi) -> (uses, triangle)
  for (size_t t = 0; t < triangles.size(); ++t)
    for (int j = 0; j < 3; ++j) {
      const int a = triangles[t][j], b = triangles[t][(j + 1) % 3];
      auto& e = edges[{std::min(a, b), std::max(a, b)}];
      if (e.first++ == 0) e.second = static_cast<int>(t);
    }
  std::vector<std::pair<Eigen::Vector2i, int>> out;
  for (const auto& [ends, use] : edges)
    if (use.first == 1) out.push_back({Eigen::Vector2i(ends.first, ends.second), use.second});
  return out;
}

TextureFrame makeTextureFrame(const std::vector<Eigen::Vector2d>& vertices,
                              const std::vector<Eigen::Vector3i>& triangles, int width, int height,
                              double band) {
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
  if (band > 0) addOutlineBand(vertices, triangles, width, height, band, &tri_of, &bary);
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
                                int target_pixels, double band_fraction) {
  if (s0p_camera.size() < 3 || triangles.empty())
    throw Error("the base mesh needs at least one triangle");
  if (!(band_fraction >= 0 && band_fraction <= 0.5))
    throw Error("the outline band must be between 0 and 0.5 of the face width");
  Eigen::Vector2d lo = s0p_camera[0], hi = s0p_camera[0];
  for (const auto& p : s0p_camera) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector2d extent = hi - lo;
  if (!(extent.minCoeff() > 0)) throw Error("the projected mean shape is degenerate");
  const double band_camera = band_fraction * extent.x();  // camera pixels
  constexpr int kMargin = 2;
  double scale;
  if (mesh_width > 0) {
    if (mesh_width <= 2 * kMargin + 2) throw Error("--mesh-width is too small");
    scale = (mesh_width - 2 * kMargin - 1) / (extent.x() + 2 * band_camera);
  } else {
    double area = 0, outline = 0;
    for (const auto& t : triangles)
      area += triangleArea(s0p_camera[t[0]], s0p_camera[t[1]], s0p_camera[t[2]]);
    for (const auto& [ends, t] : outlineEdges(triangles))
      outline += (s0p_camera[ends[0]] - s0p_camera[ends[1]]).norm();
    if (!(area > 0)) throw Error("the base mesh has no area");
    // A convex outline grown by r covers area + outline r + pi r^2 (Steiner's formula).
    scale = std::sqrt(target_pixels /
                      (area + outline * band_camera + M_PI * band_camera * band_camera));
  }
  BaseMeshGeometry g;
  g.scale = scale;
  g.band = scale * band_camera;
  const double pad = kMargin + g.band;  // frame pixels around the mean shape's box
  g.offset = Eigen::Vector2d::Constant(pad) - scale * lo;
  g.width = static_cast<int>(std::ceil(scale * extent.x() + 2 * g.band)) + 2 * kMargin + 1;
  g.height = static_cast<int>(std::ceil(scale * extent.y() + 2 * g.band)) + 2 * kMargin + 1;
  for (const auto& p : s0p_camera) g.vertices.push_back(scale * p + g.offset);
  const TextureFrame frame = makeTextureFrame(g.vertices, triangles, g.width, g.height, g.band);
  g.pixels = frame.pixels;
  return g;
}

TextureFrame textureFrameOf(const Model& model) {
  const BaseMeshGeometry& g = model.base_mesh;
  if (g.empty()) throw Error("the model has no base mesh (a shape-only model)");
  TextureFrame f = makeTextureFrame(g.vertices, model.triangles, g.width, g.height, g.band);
  if (f.pixels != g.pixels)
    throw Error("the model's stored base mesh pixels disagree with its vertices and triangles");
  return f;
}

}  // namespace aam25d
