#pragma once
// Step 1 of a 2.5D iteration: the warp at the current parameters. The pose-augmented PDM
// instance (eqs. 1, 7; its deformation turned with the head: common/warp_jacobian.h) is seen
// through the base pose and the camera (eq. 8); its projection is the mesh whose piecewise affine
// warp W(x; p, q) (eq. 41) samples the image.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "fitter/internal/fit_driver.h"
#include "fitter/internal/fit_model.h"

namespace aam25d {

struct WarpEvaluation {
  std::vector<Eigen::Vector2d> vertices;  // projected mesh
  Eigen::Matrix2Xd positions;             // W(x_p) per pixel
  Eigen::VectorXf warped;                 // I(W(x_p)), per sample (pixels x channels)
  RigidTransform offset;                  // the accumulated pose (PDM -> PDM) it was evaluated at
  std::vector<double> depths;             // camera-frame z of the mesh vertices, mm
  int image_width = 0, image_height = 0;
  std::string failure;  // non-empty: the parameters are unusable (behind the camera, ...)
};

// Samples the feature image `features` (every channel) under the mesh of `state`, on `threads`
// threads (fitter/internal/parallel.h); a state whose mesh has more than `max_outside` of its
// pixels outside the image fails.
WarpEvaluation evaluateWarp25d(const FitModel& fm, const cv::Mat& features, const FitState& state,
                               double max_outside, int threads = 1);

}  // namespace aam25d
