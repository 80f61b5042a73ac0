#include "common/model_file.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/face_detector.h"

namespace aam25d {

namespace {

using Json = nlohmann::json;

// Matrices are stored row-major (C order) so numpy reads them with a plain reshape.
Record doubleRecord(const Eigen::MatrixXd& m, bool as_vector) {
  Record r;
  r.type = RecordType::kFloat64;
  if (as_vector)
    r.dims = {static_cast<uint64_t>(m.size())};
  else
    r.dims = {static_cast<uint64_t>(m.rows()), static_cast<uint64_t>(m.cols())};
  r.bytes.resize(m.size() * 8);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = m;
  std::memcpy(r.bytes.data(), rm.data(), r.bytes.size());
  return r;
}

Record intRecord(const std::vector<int32_t>& values, uint64_t rows, uint64_t cols) {
  Record r;
  r.type = RecordType::kInt32;
  r.dims = {rows, cols};
  r.bytes.resize(values.size() * 4);
  std::memcpy(r.bytes.data(), values.data(), r.bytes.size());
  return r;
}

Record textRecord(const std::string& text) {
  Record r;
  r.type = RecordType::kText;
  r.dims = {text.size()};
  r.bytes.assign(text.begin(), text.end());
  return r;
}

class RecordReader {
 public:
  RecordReader(const RecordFile& file, const std::string& source) : file_(file), source_(source) {}

  const Record& get(const std::string& name, RecordType type) const {
    auto it = file_.records.find(name);
    if (it == file_.records.end()) throw Error(source_, "missing record '" + name + "'");
    if (it->second.type != type) throw Error(source_, "record '" + name + "' has the wrong type");
    return it->second;
  }

  Eigen::MatrixXd matrix(const std::string& name, int64_t rows = -1, int64_t cols = -1) const {
    const Record& r = get(name, RecordType::kFloat64);
    if (r.dims.size() != 2) throw Error(source_, "record '" + name + "' is not a matrix");
    check(name, r.dims[0], rows, "rows");
    check(name, r.dims[1], cols, "columns");
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(r.dims[0], r.dims[1]);
    std::memcpy(m.data(), r.bytes.data(), r.bytes.size());
    finite(name, m);
    return m;
  }

  Eigen::VectorXd vector(const std::string& name, int64_t size = -1) const {
    const Record& r = get(name, RecordType::kFloat64);
    if (r.dims.size() != 1) throw Error(source_, "record '" + name + "' is not a vector");
    check(name, r.dims[0], size, "elements");
    Eigen::VectorXd v(r.dims[0]);
    std::memcpy(v.data(), r.bytes.data(), r.bytes.size());
    finite(name, v);
    return v;
  }

  std::vector<int32_t> ints(const std::string& name, int64_t cols, uint64_t* rows) const {
    const Record& r = get(name, RecordType::kInt32);
    if (r.dims.size() != 2) throw Error(source_, "record '" + name + "' is not a matrix");
    check(name, r.dims[1], cols, "columns");
    *rows = r.dims[0];
    std::vector<int32_t> v(r.elementCount());
    std::memcpy(v.data(), r.bytes.data(), r.bytes.size());
    return v;
  }

  std::string text(const std::string& name) const {
    const Record& r = get(name, RecordType::kText);
    return std::string(r.bytes.begin(), r.bytes.end());
  }

 private:
  void check(const std::string& name, uint64_t actual, int64_t expected, const char* what) const {
    if (expected >= 0 && actual != static_cast<uint64_t>(expected))
      throw Error(source_, "record '" + name + "' has " + std::to_string(actual) + " " + what +
                               ", expected " + std::to_string(expected) +
                               " (sizes in the file disagree)");
  }
  template <typename M>
  void finite(const std::string& name, const M& m) const {
    if (!m.allFinite()) throw Error(source_, "record '" + name + "' holds non-finite numbers");
  }
  const RecordFile& file_;
  const std::string& source_;
};

const char* const kKnownRecords[] = {
    "meta", "camera.k", "camera.d", "camera.image_size", "base_pose.r", "base_pose.t", "pdm.s0",
    "pdm.phi", "pdm.variances", "mesh.triangles",
    // format 1.1: the base mesh geometry and the appearance model (absent in shape-only models)
    "base_mesh.size", "base_mesh.transform", "base_mesh.vertices", "base_mesh.pixels",
    "appearance.mean", "appearance.modes", "appearance.variances", "appearance.gain_offset",
    // format 1.2: the robust fitters' per-pixel Talwar thresholds (optional)
    "appearance.robust_scale", "detector.box_relation",
    // format 1.3: a 2D AAM's shape model, in place of the pdm.* records
    "pdm2d.s0", "pdm2d.similarity", "pdm2d.phi", "pdm2d.variances",
    // format 1.4: the MAP fit's default prior weight (optional)
    "fit.prior_weight",
    // format 1.6: dlib's HOG detector's box relation beside the cascade's (optional)
    "detector.dlib.box_relation",
    // format 1.8: a 2D model's 3D shape model for the 2D+3D fit (optional)
    "shape3d.s0", "shape3d.phi", "shape3d.variances",
    // format 1.9: the texture frame's band outside the mesh outline (optional; 0 without)
    "base_mesh.band",
    // format 1.10: the dlib anchors' default deviation (optional; none without)
    "fit.anchor_sd",
    // format 1.11: the contour landmarks' curves across the cheeks (optional; none without)
    "pdm.contour"};

// pdm.contour: one row per curve, (vertex, centre, outward, forward, lateral, depth, base angle).
constexpr int kContourColumns = 13;

// The records of the detectors' box relations (kFaceDetectorNames): the Viola-Jones cascade's
// keeps its format 1.2 name.
std::string boxRelationRecord(const std::string& detector) {
  return detector == "haar" ? "detector.box_relation" : "detector." + detector + ".box_relation";
}

// Format 1.5: coarse level i (1 = coarsest) stores its base mesh and appearance under the same
// names with the prefix "coarse<i>.", and its scalars in "coarse<i>.level".
const char* const kLevelRecords[] = {"level",
                                     "base_mesh.size",
                                     "base_mesh.transform",
                                     "base_mesh.vertices",
                                     "base_mesh.pixels",
                                     "base_mesh.band",
                                     "appearance.mean",
                                     "appearance.modes",
                                     "appearance.variances",
                                     "appearance.gain_offset",
                                     "appearance.robust_scale"};
constexpr int kMaxCoarseLevels = 8;

std::string levelPrefix(size_t i) { return "coarse" + std::to_string(i + 1) + "."; }

bool isKnownRecord(const std::string& name) {
  for (const char* k : kKnownRecords)
    if (name == k) return true;
  for (int i = 0; i < kMaxCoarseLevels; ++i)
    for (const char* k : kLevelRecords)
      if (name == levelPrefix(i) + k) return true;
  return false;
}

// `what` names the level in messages ("" for the finest, "coarse level 1: ").
void validateAppearance(const Model& model, const BaseMeshGeometry& g, const AppearanceModel& a,
                        const std::string& source, const std::string& what) {
  auto fail = [&](const std::string& message) { throw Error(source, what + message); };
  if (g.empty() && a.empty()) return;
  if (g.empty() != a.empty())
    fail("a model needs both the base mesh and the appearance, or neither");
  if (g.width <= 0 || g.height <= 0 || static_cast<long>(g.width) * g.height > 50'000'000L)
    fail("base mesh size is invalid");
  if (static_cast<int>(g.vertices.size()) != model.vertexCount())
    fail("base mesh vertices disagree with the shape model's vertex count");
  if (!(g.scale > 0) || !std::isfinite(g.scale) || !g.offset.allFinite())
    fail("base mesh transform is invalid");
  if (!(g.band >= 0 && g.band <= std::max(g.width, g.height))) fail("base mesh band is invalid");
  // The vertices lie in the texture frame (layoutBaseMesh keeps a margin), give or take a pixel:
  // one far outside would overflow the rasteriser's int pixel coordinates.
  for (size_t i = 0; i < g.vertices.size(); ++i) {
    const Eigen::Vector2d& p = g.vertices[i];
    if (!p.allFinite()) fail("base mesh vertices hold non-finite numbers");
    if (p.x() < -1 || p.y() < -1 || p.x() > g.width || p.y() > g.height)
      fail("base mesh vertex " + std::to_string(i) + " at (" + std::to_string(p.x()) + ", " +
           std::to_string(p.y()) + ") lies outside the " + std::to_string(g.width) + "x" +
           std::to_string(g.height) + " texture frame");
  }
  double area = 0;
  for (const Eigen::Vector3i& t : model.triangles) {
    const Eigen::Vector2d u = g.vertices[t[1]] - g.vertices[t[0]];
    const Eigen::Vector2d v = g.vertices[t[2]] - g.vertices[t[0]];
    area += 0.5 * std::abs(u.x() * v.y() - u.y() * v.x());
  }
  if (!(area >= 1)) fail("the base mesh triangles cover no texture frame pixels");
  for (const Eigen::Vector2i& p : g.pixels)
    if (p.x() < 0 || p.y() < 0 || p.x() >= g.width || p.y() >= g.height)
      fail("a base mesh pixel lies outside the texture frame");
  const Eigen::Index n = static_cast<Eigen::Index>(g.pixels.size()) * model.channelCount();
  if (a.mean.size() != n || a.modes.rows() != n || a.gain_offset.rows() != n ||
      a.gain_offset.cols() != 2 || a.variances.size() != a.modes.cols())
    fail("appearance sizes disagree with the " + std::to_string(g.pixels.size()) +
         " base mesh pixels of " + std::to_string(model.channelCount()) + " channel(s) (" +
         featureName(model.features) + ")");
  if (!a.mean.allFinite() || !a.modes.allFinite() || !a.variances.allFinite() ||
      !a.gain_offset.allFinite())
    fail("the appearance model holds non-finite numbers");
  if (a.robust_scale.size() != 0 && (a.robust_scale.size() != n || !a.robust_scale.allFinite() ||
                                     (a.robust_scale.array() <= 0).any()))
    fail("the robust scale must hold one positive number per base mesh pixel");
}

void validateShape2d(const Model& model, const std::string& source) {
  const ShapeModel2D& s = model.pdm2d;
  const int v = s.vertexCount();
  if (v < 3 || s.s0.size() != 2 * v)
    throw Error(source, "the 2D mean shape must hold 2 coordinates for at least 3 vertices");
  if (model.pdm.s0.size() != 0 || model.pdm.phi.size() != 0)
    throw Error(source, "a model holds either a 3D or a 2D shape model, not both");
  if (s.similarity.rows() != 2 * v || s.similarity.cols() != 4 || s.phi.rows() != 2 * v ||
      s.variances.size() != s.phi.cols())
    throw Error(source,
                "the 2D shape model's sizes disagree with its " + std::to_string(v) + " vertices");
  if (!s.s0.allFinite() || !s.similarity.allFinite() || !s.phi.allFinite() ||
      !s.variances.allFinite() || (s.variances.array() < 0).any())
    throw Error(source, "the 2D shape model holds non-finite numbers or negative variances");
  Eigen::MatrixXd basis(2 * v, 4 + s.phi.cols());
  basis << s.similarity, s.phi;
  const double off =
      (basis.transpose() * basis - Eigen::MatrixXd::Identity(basis.cols(), basis.cols()))
          .cwiseAbs()
          .maxCoeff();
  if (off > 1e-6)
    throw Error(source,
                "the 2D shape basis is not orthonormal (deviation " + std::to_string(off) + ")");
}

// The 2D+3D fit's 3D shapes: a 2D model's only, one per 2D vertex, orthonormal modes.
void validateShape3dFor2d(const Model& model, const std::string& source) {
  const ShapeModel& s = model.shape3d;
  if (s.s0.size() == 0) {
    if (s.phi.size() != 0 || s.variances.size() != 0)
      throw Error(source, "the 2D+3D shape model has modes but no mean shape");
    return;
  }
  if (!model.is2d()) throw Error(source, "only a 2D model holds a 2D+3D shape model (shape3d.*)");
  const int v = model.vertexCount();
  if (s.s0.size() != 3 * v || s.phi.rows() != 3 * v || s.variances.size() != s.phi.cols())
    throw Error(source, "the 2D+3D shape model's sizes disagree with the " + std::to_string(v) +
                            " vertices of the 2D shape");
  if (!s.s0.allFinite() || !s.phi.allFinite() || !s.variances.allFinite() ||
      (s.variances.array() < 0).any())
    throw Error(source, "the 2D+3D shape model holds non-finite numbers or negative variances");
  const double off =
      (s.phi.transpose() * s.phi - Eigen::MatrixXd::Identity(s.phi.cols(), s.phi.cols()))
          .cwiseAbs()
          .maxCoeff();
  if (s.phi.cols() && off > 1e-6)
    throw Error(source, "the 2D+3D shape modes are not orthonormal (deviation " +
                            std::to_string(off) + ")");
  if (model.shape3d_source != "em-ppca" && model.shape3d_source != "metric")
    throw Error(source, "the 2D+3D shape model's source '" + model.shape3d_source +
                            "' is neither em-ppca nor metric");
}

void validateCoarseLevels(const Model& model, const std::string& source) {
  if (model.coarse_levels.empty()) return;
  if (model.appearance.empty())
    throw Error(source, "a shape-only model cannot hold coarse-to-fine levels");
  if (model.coarse_levels.size() > static_cast<size_t>(kMaxCoarseLevels))
    throw Error(source, "more than " + std::to_string(kMaxCoarseLevels) + " coarse levels");
  size_t finer_pixels = model.base_mesh.pixels.size();
  for (size_t i = model.coarse_levels.size(); i-- > 0;) {
    const CoarseLevel& l = model.coarse_levels[i];
    const std::string what = "coarse level " + std::to_string(i + 1) + ": ";
    if (l.appearance.empty() || l.base_mesh.empty())
      throw Error(source, what + "no base mesh or appearance");
    validateAppearance(model, l.base_mesh, l.appearance, source, what);
    if (l.shape_modes < 0 || l.shape_modes > model.shapeModeCount())
      throw Error(source, what + "uses " + std::to_string(l.shape_modes) +
                              " shape modes; the shape model has " +
                              std::to_string(model.shapeModeCount()));
    if (!(std::isfinite(l.image_blur) && l.image_blur >= 0 && l.image_blur <= 100))
      throw Error(source, what + "the image blur must be in [0, 100] pixels");
    // Coarsest first: each level has fewer pixels than the next finer one.
    if (l.base_mesh.pixels.size() >= finer_pixels)
      throw Error(source, what + "has no fewer pixels than the level above it");
    finer_pixels = l.base_mesh.pixels.size();
  }
}

// Writes a base mesh and its appearance model under `prefix`.
void addAppearanceRecords(const std::function<void(const std::string&, Record)>& add,
                          const std::string& prefix, const BaseMeshGeometry& g,
                          const AppearanceModel& a) {
  add(prefix + "base_mesh.size", intRecord({g.width, g.height}, 1, 2));
  add(prefix + "base_mesh.transform",
      doubleRecord(Eigen::Vector3d(g.scale, g.offset.x(), g.offset.y()), true));
  Eigen::MatrixXd vertices(g.vertices.size(), 2);
  for (size_t i = 0; i < g.vertices.size(); ++i) vertices.row(i) = g.vertices[i].transpose();
  add(prefix + "base_mesh.vertices", doubleRecord(vertices, false));
  std::vector<int32_t> pixels;
  for (const Eigen::Vector2i& p : g.pixels) pixels.insert(pixels.end(), {p.x(), p.y()});
  add(prefix + "base_mesh.pixels", intRecord(pixels, g.pixels.size(), 2));
  // Only when there is one: a model without a band stays readable by format 1.8 readers.
  if (g.band > 0)
    add(prefix + "base_mesh.band", doubleRecord(Eigen::VectorXd::Constant(1, g.band), true));
  add(prefix + "appearance.mean", doubleRecord(a.mean, true));
  add(prefix + "appearance.modes", doubleRecord(a.modes, false));
  add(prefix + "appearance.variances", doubleRecord(a.variances, true));
  add(prefix + "appearance.gain_offset", doubleRecord(a.gain_offset, false));
  if (a.robust_scale.size() != 0)
    add(prefix + "appearance.robust_scale", doubleRecord(a.robust_scale, true));
}

// Reads what addAppearanceRecords wrote (the scalars variance_kept and training_textures are
// the caller's).
void readAppearanceRecords(const RecordReader& in, const RecordFile& file, const std::string& path,
                           const std::string& prefix, int vertices_count, int channels,
                           BaseMeshGeometry* g, AppearanceModel* a) {
  uint64_t rows = 0;
  const std::vector<int32_t> mesh_size = in.ints(prefix + "base_mesh.size", 2, &rows);
  if (rows != 1) throw Error(path, "record '" + prefix + "base_mesh.size' must be 1x2");
  g->width = mesh_size[0];
  g->height = mesh_size[1];
  const Eigen::VectorXd transform = in.vector(prefix + "base_mesh.transform", 3);
  g->scale = transform[0];
  g->offset = transform.tail<2>();
  const Eigen::MatrixXd vertices = in.matrix(prefix + "base_mesh.vertices", vertices_count, 2);
  for (Eigen::Index i = 0; i < vertices.rows(); ++i)
    g->vertices.push_back(vertices.row(i).transpose());
  const std::vector<int32_t> pixels = in.ints(prefix + "base_mesh.pixels", 2, &rows);
  for (uint64_t i = 0; i < rows; ++i) g->pixels.emplace_back(pixels[2 * i], pixels[2 * i + 1]);
  if (file.records.count(prefix + "base_mesh.band"))
    g->band = in.vector(prefix + "base_mesh.band", 1)[0];
  const int64_t n = static_cast<int64_t>(rows) * channels;
  a->mean = in.vector(prefix + "appearance.mean", n);
  a->modes = in.matrix(prefix + "appearance.modes", n);
  a->variances = in.vector(prefix + "appearance.variances", a->modes.cols());
  a->gain_offset = in.matrix(prefix + "appearance.gain_offset", n, 2);
  if (file.records.count(prefix + "appearance.robust_scale"))
    a->robust_scale = in.vector(prefix + "appearance.robust_scale", n);
}

}  // namespace

void validateModel(const Model& model, const std::string& source) {
  const int v = model.vertexCount();
  if (model.is2d())
    validateShape2d(model, source);
  else if (v < 3 || model.pdm.s0.size() != 3 * v)
    throw Error(source, "the mean shape must hold 3 coordinates for at least 3 vertices");
  if (model.landmark_count != v)
    throw Error(source, "landmark count " + std::to_string(model.landmark_count) +
                            " disagrees with the " + std::to_string(v) + " shape vertices");
  if (!model.is2d() && model.pdm.phi.rows() != 3 * v)
    throw Error(source, "shape modes have " + std::to_string(model.pdm.phi.rows()) +
                            " rows, expected " + std::to_string(3 * v));
  if (model.pdm.variances.size() != model.pdm.phi.cols())
    throw Error(source, "shape variances and shape modes disagree in count");
  if ((model.pdm.variances.array() < 0).any()) throw Error(source, "negative shape variance");
  for (const auto& [detector, box] : model.box_relations) {
    if (!isFaceDetectorName(detector))
      throw Error(source, "a box relation for the unknown face detector '" + detector + "'");
    if (box.size() != 3 || !box.allFinite() || !(box[2] > 0))
      throw Error(source, "the " + detector +
                              " detector's box relation must be 3 finite numbers with a "
                              "positive width");
  }
  if (model.prior_weight && !(std::isfinite(*model.prior_weight) && *model.prior_weight >= 0))
    throw Error(source, "the prior weight must be finite and not negative");
  if (model.anchor_sd && !(*model.anchor_sd > 0 && *model.anchor_sd <= 1))
    throw Error(source, "the anchors' deviation must lie in (0, 1]");
  for (const ContourCurve& c : model.contour_curves) {
    if (model.is2d() || c.vertex < 0 || c.vertex >= v)
      throw Error(source, "a contour curve names vertex " + std::to_string(c.vertex) +
                              (model.is2d() ? " of a 2D model" : ", out of range"));
    if (!(c.lateral > 0 && c.depth > 0 && std::isfinite(c.lateral) && std::isfinite(c.depth) &&
          std::isfinite(c.base_angle) && c.centre.allFinite() &&
          std::abs(c.outward.norm() - 1) < 1e-6 && std::abs(c.forward.norm() - 1) < 1e-6 &&
          std::abs(c.outward.dot(c.forward)) < 1e-6))
      throw Error(source, "the contour curve of vertex " + std::to_string(c.vertex) +
                              " needs positive semi-axes and orthonormal axes");
  }
  if (!model.pdm.s0.allFinite() || !model.pdm.phi.allFinite() || !model.pdm.variances.allFinite())
    throw Error(source, "the shape model holds non-finite numbers");
  if (const std::string problem = cameraProblem(model.camera); !problem.empty())
    throw Error(source, problem);
  const Eigen::Matrix3d RtR = model.base_pose.R.transpose() * model.base_pose.R;
  if (!model.base_pose.R.allFinite() || (RtR - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      model.base_pose.R.determinant() < 0)
    throw Error(source, "base pose R0 is not a rotation");
  for (const Eigen::Vector3i& t : model.triangles) {
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= v)
        throw Error(source, "triangle vertex index " + std::to_string(t[k]) + " out of range");
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      throw Error(source, "a triangle repeats vertex " + std::to_string(t[t[0] == t[1] ? 0 : 2]) +
                              " (a degenerate mesh)");
  }
  validateAppearance(model, model.base_mesh, model.appearance, source, "");
  validateCoarseLevels(model, source);
  validateShape3dFor2d(model, source);
}

void saveModel(const Model& model, const std::string& path) {
  validateModel(model, path);
  RecordFile file;
  file.magic = kModelMagic;
  file.major = kModelFormatMajor;
  file.minor = kModelFormatMinor;
  auto add = [&](const std::string& name, Record r) {
    file.order.push_back(name);
    file.records[name] = std::move(r);
  };
  Json meta = {{"format", "aam25d-model"},
               {"tool_version", model.tool_version},
               {"created", model.created},
               {"landmark_scheme", model.landmark_scheme},
               {"landmark_count", model.landmark_count},
               {"training_shapes", model.training_shapes},
               {"shape_variance_kept", model.shape_variance_kept},
               {"units", model.is2d() ? "px" : "mm"}};
  if (!model.appearance.empty()) {
    meta["appearance_variance_kept"] = model.appearance.variance_kept;
    meta["training_textures"] = model.appearance.training_textures;
    meta["features"] = featureName(model.features);
  }
  if (model.has3dShapeFor2d()) meta["shape3d_source"] = model.shape3d_source;
  add("meta", textRecord(meta.dump()));
  add("camera.k", doubleRecord(model.camera.K, false));
  add("camera.d", doubleRecord(model.camera.D, true));
  add("camera.image_size", intRecord({model.camera.width, model.camera.height}, 1, 2));
  add("base_pose.r", doubleRecord(model.base_pose.R, false));
  add("base_pose.t", doubleRecord(model.base_pose.t, true));
  if (model.is2d()) {
    add("pdm2d.s0", doubleRecord(model.pdm2d.s0, true));
    add("pdm2d.similarity", doubleRecord(model.pdm2d.similarity, false));
    add("pdm2d.phi", doubleRecord(model.pdm2d.phi, false));
    add("pdm2d.variances", doubleRecord(model.pdm2d.variances, true));
    if (model.has3dShapeFor2d()) {
      add("shape3d.s0", doubleRecord(model.shape3d.s0, true));
      add("shape3d.phi", doubleRecord(model.shape3d.phi, false));
      add("shape3d.variances", doubleRecord(model.shape3d.variances, true));
    }
  } else {
    add("pdm.s0", doubleRecord(model.pdm.s0, true));
    add("pdm.phi", doubleRecord(model.pdm.phi, false));
    add("pdm.variances", doubleRecord(model.pdm.variances, true));
  }
  std::vector<int32_t> tri;
  for (const Eigen::Vector3i& t : model.triangles) tri.insert(tri.end(), {t[0], t[1], t[2]});
  add("mesh.triangles", intRecord(tri, model.triangles.size(), 3));
  if (!model.appearance.empty()) addAppearanceRecords(add, "", model.base_mesh, model.appearance);
  for (size_t i = 0; i < model.coarse_levels.size(); ++i) {
    const CoarseLevel& l = model.coarse_levels[i];
    add(levelPrefix(i) + "level",
        doubleRecord(Eigen::Vector4d(l.shape_modes, l.image_blur, l.appearance.variance_kept,
                                     l.appearance.training_textures),
                     true));
    addAppearanceRecords(add, levelPrefix(i), l.base_mesh, l.appearance);
  }
  if (model.prior_weight)
    add("fit.prior_weight", doubleRecord(Eigen::VectorXd::Constant(1, *model.prior_weight), true));
  if (model.anchor_sd)
    add("fit.anchor_sd", doubleRecord(Eigen::VectorXd::Constant(1, *model.anchor_sd), true));
  for (const auto& [detector, box] : model.box_relations)
    add(boxRelationRecord(detector), doubleRecord(box, true));
  if (!model.contour_curves.empty()) {
    Eigen::MatrixXd rows(model.contour_curves.size(), kContourColumns);
    for (size_t i = 0; i < model.contour_curves.size(); ++i) {
      const ContourCurve& c = model.contour_curves[i];
      rows.row(i) << c.vertex, c.centre.transpose(), c.outward.transpose(), c.forward.transpose(),
          c.lateral, c.depth, c.base_angle;
    }
    add("pdm.contour", doubleRecord(rows, false));
  }
  for (const auto& [name, record] : model.extra_records)
    if (!isKnownRecord(name)) add(name, record);

  const std::vector<uint8_t> bytes = encodeRecordFile(file);
  writeFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  });
}

Model loadModel(const std::string& path) {
  const RecordFile file = decodeRecordFile(readFileBytes(path), path, kModelMagic);
  if (file.major != kModelFormatMajor)
    throw Error(path, "model format version " + std::to_string(file.major) + "." +
                          std::to_string(file.minor) + " is not supported (this tool reads " +
                          std::to_string(kModelFormatMajor) + ".x)");
  RecordReader in(file, path);
  Model model;
  model.format_version = std::to_string(file.major) + "." + std::to_string(file.minor);
  Json meta;
  try {
    meta = Json::parse(in.text("meta"));
    model.tool_version = meta.at("tool_version").get<std::string>();
    model.created = meta.at("created").get<std::string>();
    model.landmark_scheme = meta.at("landmark_scheme").get<std::string>();
    model.landmark_count = meta.at("landmark_count").get<int>();
    model.training_shapes = meta.at("training_shapes").get<int>();
    model.shape_variance_kept = meta.at("shape_variance_kept").get<double>();
  } catch (const Json::exception& e) {
    throw Error(path, std::string("the meta record is not valid: ") + e.what());
  }
  model.camera.K = in.matrix("camera.k", 3, 3);
  model.camera.D = in.vector("camera.d");
  uint64_t rows = 0;
  const std::vector<int32_t> size = in.ints("camera.image_size", 2, &rows);
  if (rows != 1) throw Error(path, "record 'camera.image_size' must be 1x2");
  model.camera.width = size[0];
  model.camera.height = size[1];
  model.base_pose.R = in.matrix("base_pose.r", 3, 3);
  model.base_pose.t = in.vector("base_pose.t", 3);
  if (file.records.count("pdm2d.s0")) {  // a 2D AAM (format 1.3)
    ShapeModel2D& s2 = model.pdm2d;
    s2.s0 = in.vector("pdm2d.s0");
    if (s2.s0.size() < 6 || s2.s0.size() % 2) throw Error(path, "record 'pdm2d.s0' is malformed");
    s2.similarity = in.matrix("pdm2d.similarity", s2.s0.size(), 4);
    s2.phi = in.matrix("pdm2d.phi", s2.s0.size());
    s2.variances = in.vector("pdm2d.variances", s2.phi.cols());
    if (file.records.count("shape3d.s0")) {  // format 1.8
      model.shape3d.s0 = in.vector("shape3d.s0", 3 * (s2.s0.size() / 2));
      model.shape3d.phi = in.matrix("shape3d.phi", model.shape3d.s0.size());
      model.shape3d.variances = in.vector("shape3d.variances", model.shape3d.phi.cols());
      model.shape3d_source = meta.value("shape3d_source", std::string());
    }
  } else {
    model.pdm.s0 = in.vector("pdm.s0");
    model.pdm.phi = in.matrix("pdm.phi", model.pdm.s0.size());
    model.pdm.variances = in.vector("pdm.variances", model.pdm.phi.cols());
  }
  const std::vector<int32_t> tri = in.ints("mesh.triangles", 3, &rows);
  for (uint64_t i = 0; i < rows; ++i)
    model.triangles.emplace_back(tri[3 * i], tri[3 * i + 1], tri[3 * i + 2]);
  if (file.records.count("appearance.mean") || file.records.count("base_mesh.size")) {
    AppearanceModel& a = model.appearance;
    try {
      a.variance_kept = meta.at("appearance_variance_kept").get<double>();
      a.training_textures = meta.at("training_textures").get<int>();
      // Format 1.6 and older: grey.
      const std::string features = meta.value("features", featureName(FeatureType::kGrey));
      const std::optional<FeatureType> type = featureTypeNamed(features);
      if (!type)
        throw Error(path, "the appearance uses the feature type '" + features +
                              "', which this version does not know (it reads " + featureNames() +
                              "; a model of a newer version?)");
      model.features = *type;
    } catch (const Json::exception& e) {
      throw Error(path, std::string("the meta record lacks the appearance fields: ") + e.what());
    }
    readAppearanceRecords(in, file, path, "", model.vertexCount(), model.channelCount(),
                          &model.base_mesh, &a);
  }
  for (int i = 0; i < kMaxCoarseLevels && file.records.count(levelPrefix(i) + "level"); ++i) {
    CoarseLevel l;
    const Eigen::VectorXd scalars = in.vector(levelPrefix(i) + "level", 4);
    if (scalars[0] != std::floor(scalars[0]) || scalars[3] != std::floor(scalars[3]) ||
        std::abs(scalars[0]) > 1e6 || std::abs(scalars[3]) > 1e9)
      throw Error(path, "record '" + levelPrefix(i) + "level' holds a non-integer count");
    l.shape_modes = static_cast<int>(scalars[0]);
    l.image_blur = scalars[1];
    l.appearance.variance_kept = scalars[2];
    l.appearance.training_textures = static_cast<int>(scalars[3]);
    readAppearanceRecords(in, file, path, levelPrefix(i), model.vertexCount(), model.channelCount(),
                          &l.base_mesh, &l.appearance);
    model.coarse_levels.push_back(std::move(l));
  }
  for (const char* detector : kFaceDetectorNames)
    if (file.records.count(boxRelationRecord(detector)))
      model.box_relations[detector] = in.vector(boxRelationRecord(detector), 3);
  if (file.records.count("fit.prior_weight"))
    model.prior_weight = in.vector("fit.prior_weight", 1)[0];
  if (file.records.count("fit.anchor_sd")) model.anchor_sd = in.vector("fit.anchor_sd", 1)[0];
  if (file.records.count("pdm.contour")) {
    const Eigen::MatrixXd rows = in.matrix("pdm.contour", -1, kContourColumns);
    for (Eigen::Index i = 0; i < rows.rows(); ++i) {
      ContourCurve c;
      if (rows(i, 0) != std::floor(rows(i, 0)) || std::abs(rows(i, 0)) > 1e6)
        throw Error(path, "record 'pdm.contour' names a non-integer vertex");
      c.vertex = static_cast<int>(rows(i, 0));
      c.centre = rows.block<1, 3>(i, 1).transpose();
      c.outward = rows.block<1, 3>(i, 4).transpose();
      c.forward = rows.block<1, 3>(i, 7).transpose();
      c.lateral = rows(i, 10);
      c.depth = rows(i, 11);
      c.base_angle = rows(i, 12);
      model.contour_curves.push_back(c);
    }
  }
  for (const auto& [name, record] : file.records)
    if (!isKnownRecord(name)) model.extra_records[name] = record;
  validateModel(model, path);
  return model;
}

}  // namespace aam25d
