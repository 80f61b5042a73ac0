#pragma once
// Landmark triangulation from two or more calibrated views: linear (DLT on undistorted,
// normalised rays), then a Ceres refinement of the reprojection error in every view, distortion
// included.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "common/rig.h"

namespace aam25d {

struct TriangulationOptions {
  // Robust (Cauchy) loss scale in pixels for the refinement; 0 (default) is least squares, the
  // maximum-likelihood estimate under Gaussian landmark noise. With three or more views, a view
  // that disagrees by far more than the scale loses influence. With two views no view can be
  // singled out (the loss would let one of them win), so two-view points always use least squares.
  double robust_scale_px = 0.0;
  int max_iterations = 50;
};

struct TriangulatedPoint {
  Eigen::Vector3d X = Eigen::Vector3d::Zero();  // camera-1 frame, mm
  double rms_px = 0;                            // reprojection RMS over the views that saw it
  int views = 0;
  std::vector<double> view_errors_px;  // per camera; NaN where the camera did not see it
};

// observations[c] is the pixel seen by camera c, or nullopt where it did not see the point.
// Needs at least two views; throws aam25d::Error otherwise.
TriangulatedPoint triangulatePoint(const Rig& rig,
                                   const std::vector<std::optional<Eigen::Vector2d>>& observations,
                                   const TriangulationOptions& options = {});

// Linear triangulation only (the starting point of triangulatePoint).
Eigen::Vector3d triangulateLinear(const Rig& rig,
                                  const std::vector<std::optional<Eigen::Vector2d>>& observations);

// Reprojection error (pixels) of X in camera c.
double reprojectionError(const Rig& rig, int camera, const Eigen::Vector3d& X,
                         const Eigen::Vector2d& observed);

}  // namespace aam25d
