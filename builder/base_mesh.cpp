#include "builder/base_mesh.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include "common/error.h"

namespace aam25d {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using DataStructure =
    CGAL::Triangulation_data_structure_2<VertexBase, CGAL::Triangulation_face_base_2<Kernel>>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, DataStructure>;
}  // namespace

std::vector<Eigen::Vector3i> delaunayTriangles(const std::vector<Eigen::Vector2d>& points) {
  std::vector<std::pair<Kernel::Point_2, int>> input;
  input.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i)
    input.emplace_back(Kernel::Point_2(points[i].x(), points[i].y()), static_cast<int>(i));
  Delaunay dt;
  dt.insert(input.begin(), input.end());
  if (dt.dimension() < 2)
    throw Error("the projected mean shape is degenerate (collinear points): cannot triangulate");
  if (dt.number_of_vertices() != points.size())
    throw Error("the projected mean shape has coincident landmarks: cannot triangulate");
  std::vector<Eigen::Vector3i> triangles;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
    Eigen::Vector3i t(f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info());
    triangles.push_back(t);
  }
  // Deterministic order: by sorted vertex triple.
  std::sort(triangles.begin(), triangles.end(),
            [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
              return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
            });
  return triangles;
}

}  // namespace aam25d
