#include "fitter/camera_rescale.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"

namespace aam25d {

namespace {

std::string sizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

bool sameAspectRatio(const Camera& camera, int width, int height) {
  if (width <= 0 || height <= 0 || camera.width <= 0 || camera.height <= 0) return false;
  const double sx = static_cast<double>(width) / camera.width;
  const double sy = static_cast<double>(height) / camera.height;
  return std::abs(sx / sy - 1.0) <= kMaxAspectMismatch;
}

Model withCameraSize(const Model& model, int width, int height) {
  const Camera& c = model.camera;
  if (width <= 0 || height <= 0)
    throw Error("cannot rescale the model camera to " + sizeText(width, height));
  if (!sameAspectRatio(c, width, height))
    throw Error("the image is " + sizeText(width, height) + " but the model's camera is " +
                sizeText(c.width, c.height) +
                ": the aspect ratios differ, so the image is not a rescaled view of the "
                "model's camera");
  Model out = model;
  if (width == c.width && height == c.height) return out;
  const double sx = static_cast<double>(width) / c.width;
  const double sy = static_cast<double>(height) / c.height;
  Eigen::Matrix3d& K = out.camera.K;
  K(0, 0) *= sx;
  K(0, 1) *= sx;
  K(0, 2) = (K(0, 2) + 0.5) * sx - 0.5;
  K(1, 1) *= sy;
  K(1, 2) = (K(1, 2) + 0.5) * sy - 0.5;
  out.camera.width = width;
  out.camera.height = height;
  // frame = scale * old_pixel + offset with old_pixel = (new_pixel + 0.5) / s - 0.5, for the
  // finest level and every coarse one.
  const double s = std::sqrt(sx * sy);
  auto rescale = [&](BaseMeshGeometry& g) {
    if (!(g.scale > 0)) return;
    g.offset += g.scale * Eigen::Vector2d(0.5 / sx - 0.5, 0.5 / sy - 0.5);
    g.scale /= s;
  };
  rescale(out.base_mesh);
  for (CoarseLevel& level : out.coarse_levels) {
    rescale(level.base_mesh);
    // The same smoothing of the face: blur^2 plus a pixel's own (0.5 px)^2 is what the level
    // was trained on, in old pixels (common/model_levels.h).
    const double b = level.image_blur;
    level.image_blur = std::sqrt(std::max(0.0, s * s * (b * b + 0.25) - 0.25));
  }
  return out;
}

}  // namespace aam25d
