#include "builder/base_pose.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace aam25d {
namespace {

// A flat-ish "face": wide in x, tall in y, shallow in z.
Points3 faceLikeShape() {
  Points3 P(3, 12);
  for (int i = 0; i < 12; ++i)
    P.col(i) = Eigen::Vector3d(60 * std::cos(i * 0.5236), 70 * std::sin(i * 0.5236),
                               15 * std::cos(i * 1.047));
  return P.colwise() - P.rowwise().mean();
}

TEST(BasePose, RecoversTheMeanTrainingPose) {
  const Points3 face = faceLikeShape();
  const Eigen::Matrix3d yaw30 =
      Eigen::AngleAxisd(0.5236, Eigen::Vector3d::UnitY()).toRotationMatrix();
  std::vector<Points3> shapes;
  for (int k = -2; k <= 2; ++k) {
    const Eigen::Matrix3d R =
        yaw30 * Eigen::AngleAxisd(0.05 * k, Eigen::Vector3d::UnitX()).toRotationMatrix();
    shapes.push_back((R * face).colwise() + Eigen::Vector3d(5 * k, 0, 700));
  }
  const GpaResult gpa = generalisedProcrustes(shapes);
  const PdmFrame frame = estimatePdmFrame(gpa);
  // The mean pose is the 30 degree yaw (up to the face's own symmetry, which this shape lacks
  // in z: the depth axis is unambiguous), t0 the mean centroid.
  EXPECT_LT((frame.base_pose.t - Eigen::Vector3d(0, 0, 700)).norm(), 1e-6);
  const Eigen::AngleAxisd err(frame.base_pose.R.transpose() * yaw30);
  EXPECT_LT(err.angle(), 1e-3);
  // In the PDM frame the mean face is shallow along z.
  const Points3 pdm_mean = frame.from_gpa * gpa.mean;
  EXPECT_LT(pdm_mean.row(2).cwiseAbs().maxCoeff(), 20.0);
}

}  // namespace
}  // namespace aam25d
