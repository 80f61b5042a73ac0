#pragma once
// A start that keeps the shape another landmarker found (e.g. dlib's iBUG-68 points), not only
// its pose: the model's pose and shape parameters fitted to the points under the PDM's Gaussian
// prior, so the generative fit begins where the landmarker ended instead of at the mean shape.
//
// Cost minimised over the pose (2.5D: R, t; 2D: the similarity q) and the shape p, with x_i the
// points and P_i the model's projection of vertex vertices[i]:
//   sum_i ||P_i(pose, p) - x_i||^2 / noise_px^2 + sum_j p_j^2 / sigma_j^2
// the MAP estimate for points with i.i.d. Gaussian noise of noise_px per coordinate. The 2.5D
// solve is Gauss-Newton with Levenberg-Marquardt damping on the undistorted points, from the
// mean shape's PnP pose (initialEstimateFromPoints); the 2D one alternates the least-squares
// similarity and the linear MAP shape, both exact steps.
#include <Eigen/Core>
#include <vector>

#include "common/model.h"
#include "fitter/types.h"

namespace aam25d {

// Throws Error as initialEstimateFromPoints does (too few points, a vertex out of range, a point
// not finite), and when noise_px is not positive and finite. The result's p has one entry per
// shape mode.
InitialEstimate initialEstimateWithShape(const Model& model, const std::vector<int>& vertices,
                                         const std::vector<Eigen::Vector2d>& points,
                                         double noise_px);

// The 2.5D cost's residuals (2 per point, the prior's one per mode, both already divided by their
// deviations) at pose and p, and their Jacobian with respect to (rotation increment w applied on
// the left, R <- exp([w]x) R; translation; p) when J is given. Exposed for the finite-difference
// test.
Eigen::VectorXd shapeStartResiduals(const Model& model, const std::vector<int>& vertices,
                                    const std::vector<Eigen::Vector2d>& points, double noise_px,
                                    const RigidTransform& pose, const Eigen::VectorXd& p,
                                    Eigen::MatrixXd* J = nullptr);

}  // namespace aam25d
