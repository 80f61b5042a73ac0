#pragma once
// Synthetic images of a model's own instances: the appearance A0 + sum lambda_i A_i mapped onto
// the 3D mesh of eq. 1 and rendered through the model camera (z-buffered, perspective-correct,
// anti-aliased). Exact ground truth (p, pose, lambda, landmarks, 3D shape) for fitter tests and
// for the robustness experiments of the paper's section 6.3.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "common/camera.h"
#include "common/model.h"
#include "datasets/synthetic_render.h"

namespace aam25d {

struct ModelInstance {
  Eigen::VectorXd p;       // shape parameters (empty: mean shape)
  RigidTransform pose;     // PDM frame -> camera frame
  Eigen::VectorXd lambda;  // m + 2 appearance parameters (empty: A0)
};

// The appearance of `lambda` as a frame-sized CV_8UC3 texture, the mesh border extended
// outwards a few pixels so that bilinear lookups at the mesh edge stay on the face.
cv::Mat modelTexture(const Model& model, const Eigen::VectorXd& lambda);

// Renders the instance over `background` (CV_8UC3 of the camera size, or empty for grey).
// Returns CV_8UC3. Throws Error for a model without appearance.
cv::Mat renderModelInstance(const Model& model, const ModelInstance& instance,
                            const cv::Mat& background = cv::Mat(), MeshRenderParams params = {});

// The instance's 3D vertices in the camera frame (3 x v) and their projections.
Points3 instanceCameraPoints(const Model& model, const ModelInstance& instance);
std::vector<Eigen::Vector2d> instanceLandmarks(const Model& model, const ModelInstance& instance);

}  // namespace aam25d
