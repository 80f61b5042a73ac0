#include "calib/triangulation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "common/error.h"

namespace aam25d {
namespace {

// Three verged cameras 200 mm apart looking at a point ~600 mm in front of camera 1's rig centre.
Rig threeCameraRig() {
  Rig rig;
  for (int c = 0; c < 3; ++c) {
    Camera cam;
    cam.K << 1200 + 10 * c, 0, 512, 0, 1200 + 10 * c, 384, 0, 0, 1;
    cam.D.resize(5);
    cam.D << -0.1, 0.05, 0.0005, -0.0007, 0;
    cam.width = 1024;
    cam.height = 768;
    rig.cameras.push_back(cam);
    const double yaw = -0.32 * c;  // verge toward the subject
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d centre(200.0 * c, 0, 0);  // in camera-1 coordinates
    rig.poses.push_back({R, -R * centre});
  }
  return rig;
}

std::vector<std::optional<Eigen::Vector2d>> observe(const Rig& rig, const Eigen::Vector3d& X) {
  std::vector<std::optional<Eigen::Vector2d>> obs;
  for (size_t c = 0; c < rig.size(); ++c)
    obs.push_back(projectPoint(rig.cameras[c], rig.poses[c].apply(X)));
  return obs;
}

TEST(Triangulation, ExactObservationsGiveThePoint) {
  const Rig rig = threeCameraRig();
  const Eigen::Vector3d X(180, -25, 650);
  const TriangulatedPoint p = triangulatePoint(rig, observe(rig, X));
  EXPECT_LT((p.X - X).norm(), 1e-6);
  EXPECT_LT(p.rms_px, 1e-6);
  EXPECT_EQ(p.views, 3);
}

TEST(Triangulation, TwoViewsSuffice) {
  const Rig rig = threeCameraRig();
  const Eigen::Vector3d X(150, 30, 620);
  auto obs = observe(rig, X);
  obs[1].reset();
  EXPECT_LT((triangulatePoint(rig, obs).X - X).norm(), 1e-6);
  obs[2].reset();
  EXPECT_THROW(triangulatePoint(rig, obs), Error);
}

TEST(Triangulation, RefinementBeatsLinearUnderNoise) {
  const Rig rig = threeCameraRig();
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 0.5);
  double err_linear = 0, err_refined = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d X(120 + 60 * noise(rng), 40 * noise(rng), 600 + 40 * noise(rng));
    auto obs = observe(rig, X);
    for (auto& o : obs) *o += Eigen::Vector2d(noise(rng), noise(rng));
    TriangulationOptions plain;
    plain.robust_scale_px = 0;
    err_linear += (triangulateLinear(rig, obs) - X).squaredNorm();
    err_refined += (triangulatePoint(rig, obs, plain).X - X).squaredNorm();
  }
  EXPECT_LE(err_refined, err_linear * 1.001);
  EXPECT_LT(std::sqrt(err_refined / 200), 1.0);  // sub-millimetre at 0.5 px noise
}

TEST(Triangulation, RobustLossResistsOneSlidingView) {
  const Rig rig = threeCameraRig();
  const Eigen::Vector3d X(160, 10, 640);
  auto obs = observe(rig, X);
  *obs[2] += Eigen::Vector2d(25, 0);  // a contour point that slid along the silhouette
  TriangulationOptions plain;
  plain.robust_scale_px = 0;
  TriangulationOptions robust_options;
  robust_options.robust_scale_px = 2.0;
  const double robust = (triangulatePoint(rig, obs, robust_options).X - X).norm();
  const double least_squares = (triangulatePoint(rig, obs, plain).X - X).norm();
  EXPECT_LT(robust, least_squares);
}

}  // namespace
}  // namespace aam25d
