#pragma once
// The pose-augmented PDM (paper eqs. 1-7) and the Jacobians of the 3D-to-2D warp with respect
// to the shape and pose parameters (section 4, eqs. 41-46, appendix A), through the full
// perspective camera with distortion (eq. 8).
//
// How the pose enters. The model is s = s0 + Phi p + Psi(s_psi) q + s_psi (eq. 1), where
//  - s_psi (3v, PDM frame, mm) is the accumulated pose offset of eq. 7: the rigid motion found
//    so far, stored as a displacement of the mean shape. The fitter folds each accepted
//    increment into it (e.g. s_psi <- R(w) (s0 + s_psi) + t - s0) and resets q to zero.
//  - q = (wx, wy, wz, tx, ty, tz) is a small pose increment in the PDM frame: a rotation vector
//    w (rad, any length; eq. 3 drops theta) about the PDM origin and a translation t (mm).
//  - Psi(s_psi) (eq. 6) is evaluated at the updated base mesh b = s0 + s_psi (not at the
//    deformed shape), so the rows of vertex k are, with (X, Y, Z) = b_k (eq. 5):
//        [  0   Z  -Y  1 0 0 ]
//        [ -Z   0   X  0 1 0 ]
//        [  Y  -X   0  0 0 1 ]
//    i.e. Psi_k q = w x b_k + t, the first-order displacement of R(w) b_k + t (eqs. 3-4).
//  Hence s = R(w) (s0 + s_psi) + t + Phi p to first order in q. Psi does not depend on q or p,
//  so s is exactly linear in p and q for a fixed s_psi.
// The camera sees x_k = proj(K, D, R0 X_k + t0) (eq. 8) with X_k the k-th point of s, R0, t0
// the fixed base pose.
//
// What the fitter fits is the pose-augmented PDM with the deformation turned with the head,
// s = T(s0 + Phi p) = s0 + s_psi + R Phi p for the accumulated pose T = (R, t) (posedInstance
// below): eq. 1 adds Phi p unturned, which is exact only for p = 0 or no rotation, while the
// builder aligns its training shapes by rigid motions (GPA), so a face turned by T has the shape
// T(s0 + Phi p). A face turned by 30 degrees with eq. 1's instance sits up to 5 px off its true
// landmarks wherever p moves the mesh by 20 mm, and the fit slides off to trade that. The
// Jacobians follow (posedVertexJacobians): d/dp = R Phi, d/dq = Psi at the deformed, posed
// shape. The eq. 1 functions stay for the paper's formulation and its tests.
//
// Row layouts: vertex Jacobians are 2v x (n or 6) with row 2k = d x_k, row 2k+1 = d y_k; warp
// Jacobians are 2N x (n or 6) with row 2i = d W_x(pixel i), row 2i+1 = d W_y(pixel i), pixels
// in TextureFrame order.
#include <Eigen/Core>
#include <vector>

#include "common/camera.h"
#include "common/model.h"
#include "common/texture_frame.h"

namespace aam25d {

// Psi(s_psi) of eq. 6: 3v x 6, evaluated at s0 + s_psi (an empty s_psi means zero).
Eigen::MatrixXd poseBasis(const Eigen::VectorXd& s0, const Eigen::VectorXd& s_psi);

// The PDM instance of eq. 1, s = s0 + Phi p + Psi(s_psi) q + s_psi, as a shape vector
// (X1..Xv, Y1..Yv, Z1..Zv). Empty p, q or s_psi mean zero.
Eigen::VectorXd pdmInstance(const ShapeModel& pdm, const Eigen::VectorXd& p,
                            const Eigen::VectorXd& q, const Eigen::VectorXd& s_psi);

// s_psi = offset(s0) - s0 (shape vector layout): the pose offset of eq. 7 that a rigid motion of
// the PDM frame (the accumulated pose, PDM -> PDM) stands for.
Eigen::VectorXd poseOffsetShape(const Eigen::VectorXd& s0, const RigidTransform& offset);

// Image positions of a shape vector's points (PDM frame) seen through the base pose (eq. 8),
// distortion included, through projectPoint.
std::vector<Eigen::Vector2d> projectedShape(const Model& model, const Eigen::VectorXd& s);

// Image positions x_k of the eq. 1 instance seen through the base pose (eq. 8), distortion
// included, through projectPoint (common/projection.h's camera model).
std::vector<Eigen::Vector2d> projectedInstance(const Model& model, const Eigen::VectorXd& p,
                                               const Eigen::VectorXd& q,
                                               const Eigen::VectorXd& s_psi);

// d pixel / d Xc (2 x 3) of projectPoint at a camera-frame point, analytic, distortion (all 8
// OpenCV coefficients) and skew included. Like projectPoint, it does not check the depth.
Eigen::Matrix<double, 2, 3> projectionJacobian(const Camera& camera, const Eigen::Vector3d& Xc);

struct VertexJacobians {
  Eigen::MatrixXd dp;  // 2v x n: d(x_k, y_k)/dp (eq. 43)
  Eigen::MatrixXd dq;  // 2v x 6: d(x_k, y_k)/dq (eq. 46)
};

// d x_k / dp and d x_k / dq at (p, q, s_psi): projectionJacobian(R0 X_k + t0) * R0 * (the rows
// of Phi, resp. Psi(s_psi), of vertex k). With D = 0 this equals eqs. 43 and 46 with M0 = K[R0|t0].
VertexJacobians vertexJacobians(const Camera& camera, const RigidTransform& base_pose,
                                const ShapeModel& pdm, const Eigen::VectorXd& p,
                                const Eigen::VectorXd& q, const Eigen::VectorXd& s_psi);
VertexJacobians vertexJacobians(const Model& model, const Eigen::VectorXd& p,
                                const Eigen::VectorXd& q, const Eigen::VectorXd& s_psi);

// The PDM's instance turned with the head: offset(s0 + Phi p) (PDM frame, shape vector layout),
// the deformation turned with the head; empty p means zero.
Eigen::VectorXd posedInstance(const ShapeModel& pdm, const Eigen::VectorXd& p,
                              const RigidTransform& offset);
// The instance the fitter fits: the same with the model's contour vertices slid to the
// silhouette of the pose (common/contour_slide.h; none where Model::contour_curves is empty).
Eigen::VectorXd posedInstance(const Model& model, const Eigen::VectorXd& p,
                              const RigidTransform& offset);

// Image positions of the model's posedInstance seen through the base pose (eq. 8), distortion
// included.
std::vector<Eigen::Vector2d> projectedPosedInstance(const Model& model, const Eigen::VectorXd& p,
                                                    const RigidTransform& offset);

// d x_k / dp and d x_k / dq of posedInstance for the increment X -> R(w) X + t on the left of
// `offset` (fitter/internal/pose.h foldIncrement): projectionJacobian * R0 * (R Phi_k, resp. the
// Psi rows of eq. 5 at the posed vertex X_k).
VertexJacobians posedVertexJacobians(const Camera& camera, const RigidTransform& base_pose,
                                     const ShapeModel& pdm, const Eigen::VectorXd& p,
                                     const RigidTransform& offset);
// The model's: of its posedInstance, the contour vertices' slide with the pose included.
VertexJacobians posedVertexJacobians(const Model& model, const Eigen::VectorXd& p,
                                     const RigidTransform& offset);

struct WarpJacobians {
  Eigen::MatrixXd dp;  // 2N x n: dW/dp (eq. 41)
  Eigen::MatrixXd dq;  // 2N x 6: dW/dq (eq. 44)
};

// dW/dp and dW/dq for every frame pixel (eqs. 41 and 44): dW/dx_k = (w_k, 0), dW/dy_k = (0, w_k)
// with w_k the barycentric weight of vertex k, so only the pixel's 3 triangle vertices count.
WarpJacobians warpJacobians(const TextureFrame& frame, const VertexJacobians& vertex);

}  // namespace aam25d
