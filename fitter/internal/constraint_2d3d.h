#pragma once
// The combined 2D+3D AAM's constraint (Xiao, Baker, Matthews and Kanade, "Real-time combined
// 2D+3D active appearance models", CVPR 2004; Matthews, Xiao and Baker, "2D vs. 3D deformable
// face models", IJCV 2007): the 2D AAM's shape s(r) must be a scaled-orthographic projection of
// an instance of the model's 3D shapes (Model::shape3d),
//   F = s(r) - P(s0_3 + Phi_3 p3; R, scale, t),   cost K ||F||^2,
// added to PO 2D's or SIC 2D's image error with K = 10^4 (the paper's weight). The 2D shape's
// increment is inverse compositional, so F's Jacobian in it is that of the whole update
// (composition, then the parameters read back, then the instance); the 3D parameters theta =
// (p3, w, scale, t) are updated additively, R <- R exp([w]x). Both Jacobians are analytic (the
// paper estimated them numerically) and tested against finite differences.
#include <Eigen/Core>
#include <vector>

#include "common/model.h"
#include "common/scaled_orthographic.h"
#include "fitter/internal/fit_model.h"

namespace aam25d {

struct Shape3dState {
  Eigen::VectorXd p3;         // 3D shape parameters
  ScaledOrthographic camera;  // the 3D instance's weak-perspective camera
};

// The 3D instance's vertices (object frame), 3 x v.
Points3 shape3dInstance(const ShapeModel& shape3d, const Eigen::VectorXd& p3);

// The parameters theta: p3 (n3), then w (3), scale (1), t (2).
int constraintParameterCount(const ShapeModel& shape3d);

// F = s - P(X(p3)), stacked (x1..xv, y1..yv) as the 2D shape vectors.
Eigen::VectorXd constraintResidual(const ShapeModel& shape3d,
                                   const std::vector<Eigen::Vector2d>& shape2d,
                                   const Shape3dState& state);

// dF/dtheta (2v x (n3 + 6)) at `state`.
Eigen::MatrixXd constraintJacobian3d(const ShapeModel& shape3d, const Shape3dState& state);

// d s(r o dr^-1) / d dr at dr = 0 (2v x (4 + n)): the 2D shape after the inverse compositional
// update (inverse_compositional.h composeInverseIncrement, then shapeParameters2d and
// shapeInstance2d) as a function of the increment, for the current vertices `shape2d`.
Eigen::MatrixXd updateJacobian2d(const FitModel& fm, const std::vector<Eigen::Vector2d>& shape2d);

// theta <- theta + d (R <- R exp([w]x)).
void apply3dIncrement(const Eigen::VectorXd& d, Shape3dState* state);

// The 3D state whose projection is nearest to `points` (one per vertex): the camera of the mean
// shape by least squares, then Gauss-Newton on theta with a Gaussian prior on p3 (each mode's
// variance against `landmark_sd` pixels of noise per coordinate).
Shape3dState fitShape3dToPoints(const ShapeModel& shape3d,
                                const std::vector<Eigen::Vector2d>& points,
                                double landmark_sd = 1.0);

}  // namespace aam25d
