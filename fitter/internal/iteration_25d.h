#pragma once
// The 2.5D algorithms' iteration (section 3): the forwards additive Gauss-Newton step of the
// pose-augmented PDM through the calibrated camera, composed from the policies of the
// algorithm's row (fitter/algorithms.h): the appearance treatment (fitter/internal/appearance_policy.h),
// the gradient (fitter/internal/gradient_policy.h) and, for the robust ones, the weighting
// (fitter/internal/robust_weighting.h). The steps every variant shares live here: the warp (eqs. 1-8,
// 41), the vertex Jacobians and the shape/pose normal equations (eqs. 41-46 through
// fitter/internal/normal_equations.h), and the update (p += dp, the pose increment folded exactly).
#include <memory>
#include <opencv2/core.hpp>

#include "fitter/internal/appearance_policy.h"
#include "fitter/internal/fit_driver.h"
#include "fitter/internal/fit_model.h"
#include "fitter/types.h"

namespace aam25d {

// `features` is the feature image of the level's image (FitModel::featuresOf of levelImage of
// the input as toGreyFloat gives it), of the model camera's size; `anchors`, where not
// empty, are kept as soft constraints (fitter/internal/landmark_anchors.h).
std::unique_ptr<FitIteration> makeIteration25d(const FitModel& fm, const Params& params,
                                               const cv::Mat& features,
                                               const LandmarkAnchors& anchors = {});

// The shape/pose normal equations at the evaluated warp `ev` (V^T B^T W B V, V^T B^T W E and
// V, through fitter/internal/normal_equations.h's vertex terms), no prior: what every 2.5D iteration
// solves, alone (one view) or summed over views (fitter/multiview_fitter.h).
ShapePoseSystem shapePoseSystem(const FitModel& fm, const Eigen::VectorXd& p,
                                const WarpEvaluation& ev, const Gradient& gradient,
                                const ErrorImage& error, int threads);

// A result's geometry for the state's p and pose offset: p, q, s_psi, landmarks, the 3D shape in
// the camera frame and the head pose.
void describeGeometry(const Model& model, const FitState& state, FitResult* result);

// Fitter::describe for a 2.5D model: shape parameters `p` (n of them) at `pose` (PDM frame ->
// camera frame).
FitResult describe25d(const FitModel& fm, const cv::Mat& features, const Eigen::VectorXd& p,
                      const RigidTransform& pose);

// unexplainedShare (fitter/internal/normal_equations.h) of the texture sampled at (p, pose); infinite
// where the mesh cannot be sampled.
double unexplainedShare25d(const FitModel& fm, const cv::Mat& features, const Eigen::VectorXd& p,
                           const RigidTransform& pose);

}  // namespace aam25d
