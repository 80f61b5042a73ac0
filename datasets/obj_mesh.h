#pragma once
// Wavefront OBJ reading for textured triangle meshes (the synthetic renderer's input).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/shape.h"

namespace aam25d {

struct TexturedMesh {
  Points3 vertices;                 // one column per vertex, millimetres
  std::vector<Eigen::Vector2d> uv;  // per vertex, OBJ convention: (0,0) bottom-left of texture
  std::vector<Eigen::Vector3i> triangles;  // 0-based vertex indices
  size_t numVertices() const { return static_cast<size_t>(vertices.cols()); }
};

// Reads `v`, `vt` and `f` records (f as v, v/vt, v//vn or v/vt/vn; negative indices count from
// the end; polygons are fanned into triangles). Vertex positions are multiplied by `scale`
// (10 for centimetres -> millimetres). UVs are per vertex: a vertex given two different texture
// coordinates (a seam) keeps the first. Other records (vn, o, g, s, usemtl, mtllib) are ignored.
// Throws Error naming the file and line for malformed records, out-of-range indices, or a mesh
// without vertices or triangles.
TexturedMesh readObj(const std::string& path, double scale = 1.0);

}  // namespace aam25d
