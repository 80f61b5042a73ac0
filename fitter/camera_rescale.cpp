#include "fitter/camera_rescale.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"
#include "common/pdm.h"

namespace aam25d {

std::string sizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

namespace {

// The frame's similarity for the new camera: frame = scale * old_pixel + offset composed with
// the least-squares similarity old_pixel = a * new_pixel + b between the mean shape's
// projections through the old and the new camera (exact when one is a scaled copy of the other).
void transferFrameSimilarity(const std::vector<Eigen::Vector2d>& old_s0p,
                             const std::vector<Eigen::Vector2d>& new_s0p, BaseMeshGeometry* g) {
  const size_t n = new_s0p.size();
  Eigen::Vector2d mo = Eigen::Vector2d::Zero(), mn = Eigen::Vector2d::Zero();
  for (size_t k = 0; k < n; ++k) {
    mo += old_s0p[k];
    mn += new_s0p[k];
  }
  mo /= double(n);
  mn /= double(n);
  double num = 0, den = 0;
  for (size_t k = 0; k < n; ++k) {
    num += (new_s0p[k] - mn).dot(old_s0p[k] - mo);
    den += (new_s0p[k] - mn).squaredNorm();
  }
  if (!(den > 0) || !(num > 0) || !std::isfinite(num / den))
    throw Error("the mean shape projects to a degenerate shape through the new camera");
  const double a = num / den;
  const Eigen::Vector2d b = mo - a * mn;
  g->offset += g->scale * b;
  g->scale *= a;
}

}  // namespace

bool sameAspectRatio(const Camera& camera, int width, int height) {
  if (width <= 0 || height <= 0 || camera.width <= 0 || camera.height <= 0) return false;
  const double sx = static_cast<double>(width) / camera.width;
  const double sy = static_cast<double>(height) / camera.height;
  return std::abs(sx / sy - 1.0) <= kMaxAspectMismatch;
}

Camera rescaledCamera(const Camera& camera, int width, int height) {
  if (width <= 0 || height <= 0 || camera.width <= 0 || camera.height <= 0)
    throw Error("cannot rescale a " + sizeText(camera.width, camera.height) + " camera to " +
                sizeText(width, height));
  Camera out = camera;
  const double sx = static_cast<double>(width) / camera.width;
  const double sy = static_cast<double>(height) / camera.height;
  Eigen::Matrix3d& K = out.K;
  K(0, 0) *= sx;
  K(0, 1) *= sx;
  K(0, 2) = (K(0, 2) + 0.5) * sx - 0.5;
  K(1, 1) *= sy;
  K(1, 2) = (K(1, 2) + 0.5) * sy - 0.5;
  out.width = width;
  out.height = height;
  return out;
}

Model withCamera(const Model& model, const Camera& camera) {
  return withView(model, camera, RigidTransform());
}

Model withView(const Model& model, const Camera& camera, const RigidTransform& camera1_to_view) {
  if (model.is2d()) throw Error("a 2D AAM has no camera to replace");
  if (const std::string problem = cameraProblem(camera); !problem.empty()) throw Error(problem);
  if (!camera.D.allFinite()) throw Error("the camera's distortion holds non-finite numbers");
  const Camera& own = model.camera;
  if (camera1_to_view.isIdentity() && camera.K == own.K && camera.D.size() == own.D.size() &&
      camera.D == own.D && camera.width == own.width && camera.height == own.height)
    return model;  // bit for bit the model's own fits
  Model out = model;
  out.camera = camera;
  out.base_pose = camera1_to_view * model.base_pose;
  if (model.base_mesh.empty()) return out;  // a shape-only model
  const Points3 s0 = shapeInstance(model.pdm, Eigen::VectorXd());
  const std::vector<Eigen::Vector2d> old_s0p = projectPoints(model.camera, model.base_pose, s0);
  const std::vector<Eigen::Vector2d> new_s0p = projectPoints(camera, out.base_pose, s0);
  transferFrameSimilarity(old_s0p, new_s0p, &out.base_mesh);
  for (size_t i = 0; i < out.coarse_levels.size(); ++i) {
    CoarseLevel& level = out.coarse_levels[i];
    transferFrameSimilarity(old_s0p, new_s0p, &level.base_mesh);
    // The level was trained on images smoothed by b plus a pixel's own (0.5 px)^2, in build
    // camera pixels; a new camera pixel is s of those (common/model_levels.h).
    const double s = model.coarse_levels[i].base_mesh.scale / level.base_mesh.scale;
    const double b = level.image_blur;
    level.image_blur = std::sqrt(std::max(0.0, s * s * (b * b + 0.25) - 0.25));
  }
  return out;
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
  if (width == c.width && height == c.height) return model;
  return withCamera(model, rescaledCamera(c, width, height));
}

}  // namespace aam25d
