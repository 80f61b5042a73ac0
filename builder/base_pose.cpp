#include "builder/base_pose.h"

#include <Eigen/Dense>

namespace aam25d {

PdmFrame estimatePdmFrame(const GpaResult& gpa) {
  // Mean orientation of the training faces in camera 1 (chordal L2 mean of the GPA rotations).
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const RigidTransform& pose : gpa.poses) {
    sum += pose.R;
    centre += pose.t;
  }
  const Eigen::Matrix3d mean_rotation = nearestRotation(sum);
  centre /= static_cast<double>(gpa.poses.size());

  // The mean face as the camera sees it on average; its thinnest direction is the depth axis.
  const Points3 seen = mean_rotation * gpa.mean;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(seen * seen.transpose());
  Eigen::Vector3d z = eig.eigenvectors().col(0);  // smallest eigenvalue first
  if (z.z() < 0) z = -z;
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z.x() * z;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY().cross(z);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d face_axes;  // columns: the PDM axes in camera coordinates
  face_axes << x, y, z;

  PdmFrame frame;
  frame.from_gpa = face_axes.transpose() * mean_rotation;
  // Shape i in camera 1: R_i * mean = R_i * from_gpa^T * pdm_mean, so its PDM pose is
  // R_i * from_gpa^T, whose mean is mean_rotation * from_gpa^T = face_axes.
  Eigen::Matrix3d pose_sum = Eigen::Matrix3d::Zero();
  for (const RigidTransform& pose : gpa.poses) pose_sum += pose.R * frame.from_gpa.transpose();
  frame.base_pose.R = nearestRotation(pose_sum);
  frame.base_pose.t = centre;
  return frame;
}

}  // namespace aam25d
