#include "datasets/obj_mesh.h"

#include <cmath>
#include <fstream>
#include <locale>
#include <sstream>

#include "common/error.h"

namespace aam25d {
namespace {

// Parses one OBJ index ("12", "-1"); 0 is invalid in OBJ. Returns a 0-based index.
bool parseIndex(const std::string& text, int count, int* index) {
  if (text.empty()) return false;
  size_t used = 0;
  long value = 0;
  try {
    value = std::stol(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  if (used != text.size() || value == 0) return false;
  const long zero_based = value > 0 ? value - 1 : count + value;
  if (zero_based < 0 || zero_based >= count) return false;
  *index = static_cast<int>(zero_based);
  return true;
}

}  // namespace

TexturedMesh readObj(const std::string& path, double scale) {
  std::ifstream in(path);
  if (!in) throw Error(path, "cannot open the OBJ file");

  std::vector<Eigen::Vector3d> positions;
  std::vector<Eigen::Vector2d> texcoords;
  struct Corner {
    int v;
    int vt;  // -1 when absent
  };
  std::vector<std::vector<Corner>> polygons;
  std::vector<int> polygon_lines;

  std::string line;
  int line_no = 0;
  auto fail = [&](const std::string& problem) {
    throw Error(path, "line " + std::to_string(line_no) + ": " + problem);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream fields(line);
    fields.imbue(std::locale::classic());  // OBJ uses '.' whatever the user's locale
    std::string tag;
    if (!(fields >> tag) || tag[0] == '#') continue;
    if (tag == "v") {
      Eigen::Vector3d p;
      if (!(fields >> p.x() >> p.y() >> p.z()) || !p.allFinite()) {
        fail("a vertex needs three finite numbers: '" + line + "'");
      }
      positions.push_back(p * scale);
    } else if (tag == "vt") {
      Eigen::Vector2d t;
      if (!(fields >> t.x() >> t.y()) || !t.allFinite()) {
        fail("a texture coordinate needs two finite numbers: '" + line + "'");
      }
      texcoords.push_back(t);
    } else if (tag == "f") {
      std::vector<Corner> polygon;
      std::string token;
      while (fields >> token) {
        const size_t slash1 = token.find('/');
        const std::string v_text = token.substr(0, slash1);
        std::string vt_text;
        if (slash1 != std::string::npos) {
          const size_t slash2 = token.find('/', slash1 + 1);
          vt_text = token.substr(
              slash1 + 1, slash2 == std::string::npos ? std::string::npos : slash2 - slash1 - 1);
        }
        Corner corner{-1, -1};
        if (!parseIndex(v_text, static_cast<int>(positions.size()), &corner.v)) {
          fail("face vertex '" + token + "' is not an index into the " +
               std::to_string(positions.size()) + " vertices read so far");
        }
        if (!vt_text.empty() &&
            !parseIndex(vt_text, static_cast<int>(texcoords.size()), &corner.vt)) {
          fail("face texture index in '" + token + "' is not an index into the " +
               std::to_string(texcoords.size()) + " texture coordinates read so far");
        }
        polygon.push_back(corner);
      }
      if (polygon.size() < 3) fail("a face needs at least three vertices: '" + line + "'");
      polygons.push_back(std::move(polygon));
      polygon_lines.push_back(line_no);
    } else if (tag == "vn" || tag == "vp" || tag == "o" || tag == "g" || tag == "s" ||
               tag == "usemtl" || tag == "mtllib" || tag == "l" || tag == "p") {
      continue;
    } else {
      fail("unknown record '" + tag + "'");
    }
  }
  if (in.bad()) throw Error(path, "read error");
  if (positions.empty()) throw Error(path, "no vertices ('v' records): not a mesh");
  if (polygons.empty()) throw Error(path, "no faces ('f' records): not a mesh");

  TexturedMesh mesh;
  mesh.vertices.resize(3, static_cast<Eigen::Index>(positions.size()));
  for (size_t i = 0; i < positions.size(); ++i) mesh.vertices.col(i) = positions[i];
  mesh.uv.assign(positions.size(), Eigen::Vector2d::Zero());
  std::vector<bool> has_uv(positions.size(), false);
  for (size_t p = 0; p < polygons.size(); ++p) {
    const auto& polygon = polygons[p];
    for (const Corner& c : polygon) {
      if (c.vt >= 0 && !has_uv[c.v]) {
        mesh.uv[c.v] = texcoords[c.vt];
        has_uv[c.v] = true;
      }
    }
    for (size_t k = 1; k + 1 < polygon.size(); ++k) {
      const Eigen::Vector3i tri(polygon[0].v, polygon[k].v, polygon[k + 1].v);
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
        line_no = polygon_lines[p];
        fail("degenerate face: a vertex is repeated");
      }
      mesh.triangles.push_back(tri);
    }
  }
  return mesh;
}

}  // namespace aam25d
