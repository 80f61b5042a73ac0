#pragma once
// Fits the metric 3D PDM to one image's 2D landmarks: shape p and 6-DOF pose (PDM frame ->
// camera) such that the perspective projection (distortion included) of s0 + Phi p meets the
// landmarks. The result is the ground truth that the fitting experiments perturb (eqs. 48-49), so
// the solve is run to tight tolerances.
//
// Cost minimised (x_i the landmarks, w_i the per-landmark weights, sigma_j^2 the mode variances):
//   sum_i w_i ||project(camera, R(w) (s0_i + Phi_i p) + t) - x_i||^2
//     + prior_weight * sum_j p_j^2 / sigma_j^2
// This is the MAP estimate for landmarks with i.i.d. Gaussian noise of variance prior_weight
// (px^2) per coordinate under the PDM's Gaussian shape prior: prior_weight = 4 means "landmarks
// are good to about 2 px"; 0 gives the plain least-squares fit.
#include <Eigen/Core>
#include <vector>

#include "common/camera.h"
#include "common/landmarks.h"
#include "common/model.h"
#include "common/shape.h"

namespace aam25d {

struct PdmFitOptions {
  double prior_weight = 4.0;  // landmark noise variance, px^2 (see above); 0: no shape prior
  // Per-landmark weights w_i >= 0 (e.g. 0 for a missing point, < 1 for a sliding contour point);
  // empty: all 1.
  Eigen::VectorXd landmark_weights;
  // > 0: Huber loss of this scale (px) on each landmark's residual, against gross outliers.
  double robust_scale_px = 0;
  int max_iterations = 200;
  // The model's contour curves (Model::contour_curves): their vertices slide to the silhouette
  // of the fitted pose as the fitter's do (common/contour_slide.h), so that the meshes the
  // builder samples textures with follow the fitter's convention. Empty: fixed points.
  std::vector<ContourCurve> contour_curves;
};

struct PdmFit {
  Eigen::VectorXd p;    // shape parameters, one per mode
  RigidTransform pose;  // PDM frame -> camera frame
  double rms_px = 0;    // reprojection RMS (point distance) over the landmarks with w_i > 0
  int iterations = 0;   // Ceres iterations of the final solve
  bool converged = false;
};

// The rigid pose (points' frame -> camera) that best reprojects `points` onto the landmarks
// with weights[i] > 0: EPnP refined by OpenCV's iterative (LM) solver, and SQPnP as a second
// candidate; the one that reprojects best wins. Both see distortion. Throws Error naming
// landmarks.source when fewer than 6 landmarks have weight, or no candidate puts the face in
// front of the camera.
RigidTransform poseFromLandmarks(const Camera& camera, const Points3& points,
                                 const Landmarks2D& landmarks, const Eigen::VectorXd& weights);

// The per-landmark weights fitPdmToLandmarks uses (options.landmark_weights, else all 1), after
// its checks of the input: Error naming landmarks.source for a landmark count other than the
// PDM's vertex count, a malformed PDM, malformed weights, a non-finite landmark, a bad prior
// weight or a prior without positive variances.
Eigen::VectorXd checkedLandmarkWeights(const ShapeModel& pdm, const Landmarks2D& landmarks,
                                       const PdmFitOptions& options);

// Throws Error naming landmarks.source when the landmark count differs from the PDM's vertex
// count, when the weights are malformed, or when the pose cannot be initialised.
PdmFit fitPdmToLandmarks(const ShapeModel& pdm, const Camera& camera, const Landmarks2D& landmarks,
                         const PdmFitOptions& options = {});

}  // namespace aam25d
