#include "fitter/internal/pose.h"

#include <Eigen/Geometry>
#include <cmath>

namespace aam25d {

Eigen::Matrix3d rotationFromVector(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  if (theta < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
}

Eigen::Vector3d rotationVector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

RigidTransform foldIncrement(const RigidTransform& offset, const Eigen::Matrix<double, 6, 1>& q) {
  const RigidTransform step{rotationFromVector(q.head<3>()), q.tail<3>()};
  return step * offset;
}

Eigen::Matrix<double, 6, 1> poseVector(const RigidTransform& T) {
  Eigen::Matrix<double, 6, 1> q;
  q << rotationVector(T.R), T.t;
  return q;
}

HeadPose headPoseOf(const RigidTransform& pdm_to_camera) {
  HeadPose h;
  h.pdm_to_camera = pdm_to_camera;
  const Eigen::Matrix3d& R = pdm_to_camera.R;
  // R = Ry(a) Rx(b) Rz(c): R(1,2) = -sin b, R(0,2) = sin a cos b, R(2,2) = cos a cos b,
  // R(1,0) = cos b sin c, R(1,1) = cos b cos c.
  const double rad = 180.0 / M_PI;
  h.pitch = std::asin(std::clamp(-R(1, 2), -1.0, 1.0)) * rad;
  h.yaw = std::atan2(R(0, 2), R(2, 2)) * rad;
  h.roll = std::atan2(R(1, 0), R(1, 1)) * rad;
  return h;
}

}  // namespace aam25d
