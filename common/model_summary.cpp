#include "common/model_summary.h"

#include <cmath>

#include "common/eigen_json.h"
#include "common/landmark_schemes.h"
#include "common/model_levels.h"
#include "common/pdm.h"

namespace aam25d {

namespace {

using Json = nlohmann::json;

// The points the model's scheme shares with iBUG-68 (what dlib's 68 points mark), as
// [model index, iBUG-68 index] pairs, 0-based.
Json sharedWithIbug68Json(const Model& m) {
  Json pairs = Json::array();
  for (const auto& [own, ibug] : sharedWithIbug68(m.landmark_scheme, m.landmark_count))
    pairs.push_back({own, ibug});
  return pairs;
}

// The coarse-to-fine levels, coarsest first, the finest last (one entry for a one-level model;
// none for a shape-only model).
Json levelsJson(const Model& m) {
  Json levels = Json::array();
  if (m.appearance.empty()) return levels;
  auto add = [&](const BaseMeshGeometry& g, const AppearanceModel& a, int shape_modes,
                 double blur) {
    levels.push_back({{"pixels", g.pixels.size()},
                      {"texture_frame", {g.width, g.height}},
                      {"outline_band_px", g.band},
                      {"shape_modes", shape_modes},
                      {"appearance_modes", a.modeCount()},
                      {"image_blur_px", blur}});
  };
  for (const CoarseLevel& l : m.coarse_levels)
    add(l.base_mesh, l.appearance, l.shape_modes, l.image_blur);
  add(m.base_mesh, m.appearance, m.shapeModeCount(), 0);
  return levels;
}

// Per detector the model measured: {"dx", "dy", "width"} in box widths.
Json boxRelationsJson(const Model& m) {
  Json out = Json::object();
  for (const auto& [detector, r] : m.box_relations)
    out[detector] = {{"dx", r[0]}, {"dy", r[1]}, {"width", r[2]}};
  return out;
}

// A 2D AAM: its 2D shape model in pixels instead of the metric PDM, camera and base pose.
Json summaryJson2d(const Model& m) {
  const int v = m.landmark_count;
  Json mean = Json::array();
  for (int k = 0; k < v; ++k) mean.push_back({m.pdm2d.s0[k], m.pdm2d.s0[v + k]});
  return {{"format_version", m.format_version},
          {"kind", "2d"},
          {"tool_version", m.tool_version},
          {"created", m.created},
          {"landmark_scheme", m.landmark_scheme},
          {"landmarks", m.landmark_count},
          {"training_shapes", m.training_shapes},
          {"shape_modes", m.pdm2d.modeCount()},
          {"shape_variance_kept", m.shape_variance_kept},
          {"shape_mode_variances_px2", vectorToJson(m.pdm2d.variances)},
          {"mean_shape_px", mean},
          {"training_image_size", {m.camera.width, m.camera.height}},
          {"triangles", m.triangles.size()},
          {"appearance_modes", m.appearance.modeCount()},
          {"features", featureName(m.features)},
          {"channels", m.channelCount()},
          {"pixels", m.base_mesh.pixels.size()},
          {"appearance_variance_kept", m.appearance.variance_kept},
          {"texture_frame", {m.base_mesh.width, m.base_mesh.height}},
          {"levels", levelsJson(m)},
          {"box_relations", boxRelationsJson(m)},
          {"ibug68_shared", sharedWithIbug68Json(m)}};
}

}  // namespace

Json modelSummaryJson(const Model& m) {
  if (m.is2d()) return summaryJson2d(m);
  // One [x, y, z] row per landmark.
  const Json mean = matrixToJson(shapeToPoints(m.pdm.s0).transpose());
  const Json D = vectorToJson(m.camera.D);
  const Json variances = vectorToJson(m.pdm.variances);
  const double ipd = interPupillaryDistance(m);
  Json sliding = Json::array();  // the contour vertices that slide (format 1.11)
  for (const ContourCurve& c : m.contour_curves) sliding.push_back(c.vertex);
  return {{"format_version", m.format_version},
          {"kind", "2.5d"},
          {"tool_version", m.tool_version},
          {"created", m.created},
          {"landmark_scheme", m.landmark_scheme},
          {"landmarks", m.landmark_count},
          {"training_shapes", m.training_shapes},
          {"shape_modes", m.pdm.modeCount()},
          {"shape_variance_kept", m.shape_variance_kept},
          {"shape_mode_variances_mm2", variances},
          {"mean_shape_mm", mean},
          {"inter_pupillary_mm", std::isfinite(ipd) ? Json(ipd) : Json()},
          {"camera",
           {{"K", matrixToJson(m.camera.K)},
            {"D", D},
            {"image_size", {m.camera.width, m.camera.height}}}},
          {"base_pose",
           {{"R", matrixToJson(m.base_pose.R)},
            {"t", {m.base_pose.t.x(), m.base_pose.t.y(), m.base_pose.t.z()}}}},
          {"triangles", m.triangles.size()},
          {"appearance_modes", m.appearance.modeCount()},
          {"features", featureName(m.features)},
          {"channels", m.channelCount()},
          {"pixels", m.base_mesh.pixels.size()},
          {"appearance_variance_kept",
           m.appearance.empty() ? Json() : Json(m.appearance.variance_kept)},
          {"texture_frame", {m.base_mesh.width, m.base_mesh.height}},
          {"levels", levelsJson(m)},
          {"box_relations", boxRelationsJson(m)},
          {"ibug68_shared", sharedWithIbug68Json(m)},
          {"sliding_contour_vertices", sliding}};
}

}  // namespace aam25d
