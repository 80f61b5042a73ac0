#pragma once
// The texture frame: the projected base mesh s0p rasterised once (paper eq. 9, figure 7). Every
// pixel inside the mesh knows its triangle and its barycentric weights, and every vertex knows
// the pixels it moves (the sparse images dW/dx_k, dW/dy_k). Builder and fitter share it.
#include <Eigen/Core>
#include <utility>
#include <vector>

#include "common/model.h"

namespace aam25d {

struct TextureFrame {
  int width = 0, height = 0;
  std::vector<Eigen::Vector2d> vertices;  // s0p in frame pixels
  std::vector<Eigen::Vector3i> triangles;
  std::vector<Eigen::Vector2i> pixels;  // (x, y), row-major order
  std::vector<int> pixel_triangle;      // triangle index of each pixel
  // Per pixel, the weights (1 - alpha - beta, alpha, beta) of its triangle's three vertices:
  // W(x) = sum_k weights(k, i) * vertex_k (eq. 9).
  Eigen::Matrix3Xd weights;
  // dW/dx_k = dW/dy_k: for vertex k, (pixel index, weight) of every pixel whose triangle uses k.
  std::vector<std::vector<std::pair<int, double>>> vertex_pixels;
  // Frame-sized map from (x, y) to pixel index, -1 outside the mesh (row-major, width x height).
  std::vector<int> index;

  int pixelCount() const { return static_cast<int>(pixels.size()); }
  int indexAt(int x, int y) const {
    return x < 0 || y < 0 || x >= width || y >= height ? -1 : index[y * width + x];
  }
};

// Rasterises the mesh: a pixel belongs to the first triangle that contains its centre. With
// `band` > 0, a pixel outside the mesh but within `band` frame pixels of its outline belongs to
// the triangle of the nearest outline edge, its weights that triangle's affine map extended
// past the edge: the frame then also holds the strip just outside the face (the contour's edge
// against the background), which moves with the outline vertices.
TextureFrame makeTextureFrame(const std::vector<Eigen::Vector2d>& vertices,
                              const std::vector<Eigen::Vector3i>& triangles, int width, int height,
                              double band = 0);

// (alpha, beta) with p = a + alpha (b - a) + beta (c - a): the weights of b and c in the
// triangle's affine map, also for p outside it (the outline band). False for a sliver, which
// has no affine map.
bool affineCoordinates(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                       const Eigen::Vector2d& p, Eigen::Vector2d* alpha_beta);

// The mesh's outline: every edge (its two vertex indices, ascending) that only one triangle has,
// with that triangle's index; sorted by the vertex pair.
std::vector<std::pair<Eigen::Vector2i, int>> outlineEdges(
    const std::vector<Eigen::Vector3i>& triangles);

// Places s0p (camera pixels) in a texture frame `mesh_width` pixels wide (margin included);
// mesh_width <= 0 picks the width at which the mesh and its band hold about `target_pixels`
// pixels. `band_fraction` sets the outline band (makeTextureFrame) as a fraction of the mean
// shape's width.
BaseMeshGeometry layoutBaseMesh(const std::vector<Eigen::Vector2d>& s0p_camera,
                                const std::vector<Eigen::Vector3i>& triangles, int mesh_width,
                                int target_pixels = 25000, double band_fraction = 0);

// The frame of a model's stored base mesh geometry.
TextureFrame textureFrameOf(const Model& model);

}  // namespace aam25d
