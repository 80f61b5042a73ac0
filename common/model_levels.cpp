#include "common/model_levels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace aam25d {

Model untexturedCopy(const Model& model) {
  Model out;
  out.format_version = model.format_version;
  out.tool_version = model.tool_version;
  out.created = model.created;
  out.landmark_scheme = model.landmark_scheme;
  out.landmark_count = model.landmark_count;
  out.training_shapes = model.training_shapes;
  out.shape_variance_kept = model.shape_variance_kept;
  out.camera = model.camera;
  out.base_pose = model.base_pose;
  out.pdm = model.pdm;
  out.pdm2d = model.pdm2d;
  out.shape3d = model.shape3d;
  out.shape3d_source = model.shape3d_source;
  out.triangles = model.triangles;
  out.base_mesh = model.base_mesh;
  out.features = model.features;
  out.box_relations = model.box_relations;
  out.prior_weight = model.prior_weight;
  out.anchor_sd = model.anchor_sd;
  out.contour_curves = model.contour_curves;
  out.extra_records = model.extra_records;
  return out;
}

Model levelModel(const Model& model, int level) {
  if (level < 0 || level >= levelCount(model))
    throw Error("levelModel: level " + std::to_string(level) + " of a model with " +
                std::to_string(levelCount(model)) + " levels");
  Model out = untexturedCopy(model);
  if (level == levelCount(model) - 1) {
    out.appearance = model.appearance;
    return out;
  }
  const CoarseLevel& l = model.coarse_levels[level];
  out.base_mesh = l.base_mesh;
  out.appearance = l.appearance;
  if (model.is2d()) {
    out.pdm2d.phi = model.pdm2d.phi.leftCols(l.shape_modes);
    out.pdm2d.variances = model.pdm2d.variances.head(l.shape_modes);
  } else {
    out.pdm.phi = model.pdm.phi.leftCols(l.shape_modes);
    out.pdm.variances = model.pdm.variances.head(l.shape_modes);
  }
  return out;
}

std::string coarseLevelSummary(const Model& model, size_t i) {
  const CoarseLevel& l = model.coarse_levels.at(i);
  char text[200];
  std::snprintf(text, sizeof text,
                "level %zu of %zu: %zu pixels in a %dx%d frame, images smoothed by %.2f px, %d "
                "shape and %d appearance modes",
                i + 1, model.coarse_levels.size() + 1, l.base_mesh.pixels.size(), l.base_mesh.width,
                l.base_mesh.height, l.image_blur, l.shape_modes, l.appearance.modeCount());
  return text;
}

double levelImageBlur(double frame_scale) {
  if (!(frame_scale > 0)) throw Error("levelImageBlur: the frame scale must be positive");
  return 0.5 * std::sqrt(std::max(0.0, 1.0 / (frame_scale * frame_scale) - 1.0));
}

cv::Mat levelImage(const cv::Mat& grey, double sigma) {
  if (!(sigma > 0)) return grey;
  cv::Mat out;
  // A kernel of +-3 sigma: the Gaussian beyond holds 0.3 % of its weight.
  const int half = static_cast<int>(std::ceil(3 * sigma));
  cv::GaussianBlur(grey, out, cv::Size(2 * half + 1, 2 * half + 1), sigma, sigma,
                   cv::BORDER_REPLICATE);
  return out;
}

}  // namespace aam25d
