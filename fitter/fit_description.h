#pragma once
// What a fit state means in the camera's terms: the PDM instance for (p, pose) in the camera
// frame, its projected landmarks and the head pose; and the names and measures of fit results.
// Below the Fitter (fitter/fitter.h): the fitting core describes its iterates with it too.
#include <Eigen/Core>
#include <vector>

#include "common/camera.h"
#include "common/model.h"
#include "fitter/types.h"

namespace aam25d {

// The PDM instance of a result in the camera frame and its projection, for (p, pose): the
// deformed shape s0 + Phi p moved by the pose (common/warp_jacobian.h posedInstance).
FitResult describeFit(const Model& model, const Eigen::VectorXd& p, const RigidTransform& pose);

// 2D point RMS (pixels) between two landmark sets of the same size.
double pointRms(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b);

}  // namespace aam25d
