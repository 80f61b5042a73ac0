#pragma once
// Evaluating the PDM and projecting its shapes (eqs. 1 and 8), shared by builder and fitter.
#include <Eigen/Core>
#include <vector>

#include "common/camera.h"
#include "common/model.h"
#include "common/shape.h"

namespace aam25d {

// s = s0 + Phi p as points (PDM frame, mm).
Points3 shapeInstance(const ShapeModel& pdm, const Eigen::VectorXd& p);

// Pixel positions of PDM-frame points seen through `pose` (PDM -> camera) by `camera`,
// distortion included.
std::vector<Eigen::Vector2d> projectPoints(const Camera& camera, const RigidTransform& pose,
                                           const Points3& points);

}  // namespace aam25d

namespace aam25d {

// Distance (mm) between the eye centres of the mean shape, where the scheme's eyes are known;
// NaN otherwise.
double interPupillaryDistance(const Model& model);

}  // namespace aam25d
