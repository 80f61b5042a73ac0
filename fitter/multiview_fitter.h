#pragma once
// One 2.5D AAM fitted to the synchronised images of a calibrated rig's cameras at once (the
// multi-view AAM of Koterba, Baker, Matthews et al., "Multi-View AAM Fitting and Camera
// Calibration", ICCV 2005, here with the rig known): one shape p and one head pose, shared by
// every view, each view warped through its own camera (intrinsics, distortion, its pose in camera
// 1's frame), each with its own appearance parameters lambda (modes, gain and offset: the cameras
// differ in exposure). Several views fix what one cannot: the face's size against its depth, so
// the 3D shape and pose come out metric.
//
// The iteration is the one-view algorithm's on the same driver (fitter/internal/fit_driver.h): per view,
// the warp, the error image, the gradient and the shape/pose normal equations of
// fitter/internal/normal_equations.h; each view's lambda block is eliminated (its Schur complement,
// AppearancePolicy::reduce), the views' reduced systems are summed with the shape prior once,
// and each view's lambda increment is back-substituted. Finest level only.
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "common/camera.h"
#include "common/model.h"
#include "fitter/size_mode.h"
#include "fitter/types.h"

namespace aam25d {

class FitModel;

// A camera of the rig: camera1_to_view maps camera 1's points into this camera's frame
// (common/rig.h's poses); the first view is camera 1, at the identity. Its camera may be the
// rig file's calibration of the model's camera rather than the model's own (withView).
struct RigView {
  Camera camera;
  RigidTransform camera1_to_view;
};

struct MultiViewFitResult {
  // Camera 1's frame: p, the head pose, the 3D shape in mm, view 1's landmarks; status,
  // iterations, cost and error over all views (the RMS over every view's samples).
  FitResult fit;
  std::vector<std::vector<Eigen::Vector2d>> view_landmarks;  // per view, image pixels
  std::vector<Eigen::VectorXd> view_lambda;  // per view: modes, gain, offset (empty: no image)
  std::vector<double> view_error;            // per view, the model's units (NaN: no image)
  // The fitted face's size against the model's mean (fitter/size_mode.h); 1 when the fit does
  // not measure it (one view, or size_sd 0). fit.p then ends with the size mode's coefficient.
  double size_ratio = 1;
};

class MultiViewFitter {
 public:
  // Throws Error for fewer than one view, a first view not at the identity, a 2D model or
  // algorithm, or a model without appearance.
  // With two or more views the face's size is fitted too, as one more shape mode with a prior
  // of standard deviation `size_sd` (a share of the mean's size; 0: the model's sizes only).
  MultiViewFitter(const Model& model, const std::vector<RigView>& views, Params params = {},
                  double size_sd = kFaceSizeSd);

  // `images[k]` is view k's image, of its camera's size, or empty where the view has no frame
  // (it is left out; at least one view must have one); `start.pose` is in camera 1's frame.
  // Every view's landmarks are given, also where it had no image (where the face projects).
  MultiViewFitResult fit(const std::vector<cv::Mat>& images, const InitialEstimate& start) const;

  int viewCount() const { return static_cast<int>(views_.size()); }
  // The model as view k sees it (withView), with the size mode where the fit has one.
  const Model& viewModel(int k) const;
  bool fitsSize() const { return fits_size_; }

 private:
  std::vector<std::shared_ptr<const FitModel>> views_;
  Params params_;
  bool fits_size_ = false;
};

}  // namespace aam25d
