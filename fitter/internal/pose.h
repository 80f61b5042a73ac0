#pragma once
// Pose bookkeeping of the fit: the accumulated pose offset s_psi of eq. 7 kept as the rigid
// motion it represents, folded exactly with each linear increment q of eqs. 3-5.
#include <Eigen/Core>

#include "common/camera.h"
#include "common/warp_jacobian.h"  // poseOffsetShape
#include "fitter/types.h"

namespace aam25d {

// Rodrigues (eq. 2) of a rotation vector (axis * angle, radians).
Eigen::Matrix3d rotationFromVector(const Eigen::Vector3d& w);
Eigen::Vector3d rotationVector(const Eigen::Matrix3d& R);

// The offset after an increment q = (w, t) about the PDM origin: X -> R(w) offset(X) + t. The
// paper's s_psi <- s_psi + Psi q is this to first order; folding with the exact rotation keeps
// the mesh rigid over long sequences instead of letting first-order errors accumulate.
RigidTransform foldIncrement(const RigidTransform& offset, const Eigen::Matrix<double, 6, 1>& q);

// (w, t) of a rigid motion.
Eigen::Matrix<double, 6, 1> poseVector(const RigidTransform& T);

// R, t and yaw/pitch/roll (R = Ry(yaw) Rx(pitch) Rz(roll)) of a PDM -> camera transform.
HeadPose headPoseOf(const RigidTransform& pdm_to_camera);

}  // namespace aam25d
