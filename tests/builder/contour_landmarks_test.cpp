#include "builder/contour_landmarks.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace aam25d {
namespace {

// Three cameras on a line, verged on a point 600 mm ahead of the middle one.
Rig threeCameras() {
  Rig rig;
  for (int c = 0; c < 3; ++c) {
    Camera cam;
    cam.K << 1500, 0, 512, 0, 1500, 512, 0, 0, 1;
    cam.D = Eigen::VectorXd::Zero(5);
    cam.width = cam.height = 1024;
    rig.cameras.push_back(cam);
    const Eigen::Vector3d centre(-150.0 + 150.0 * c, 0, 0);
    const Eigen::Vector3d target(0, 0, 600);
    const Eigen::Vector3d z = (target - centre).normalized();
    const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
    Eigen::Matrix3d R;
    R.row(0) = x;
    R.row(1) = z.cross(x);
    R.row(2) = z;
    rig.poses.push_back({R, -R * centre});
  }
  // Express everything relative to camera 1, as calibrations do.
  const RigidTransform to_first = rig.poses[0].inverse();
  for (auto& pose : rig.poses) pose = pose * to_first;
  return rig;
}

std::vector<std::optional<Eigen::Vector2d>> observe(const Rig& rig, const Eigen::Vector3d& X) {
  std::vector<std::optional<Eigen::Vector2d>> obs;
  for (size_t c = 0; c < rig.size(); ++c)
    obs.push_back(projectPoint(rig.cameras[c], rig.poses[c].apply(X)));
  return obs;
}

// A shallow face-like point cloud facing camera `facing` (in camera 1's frame).
Points3 faceFacing(const Rig& rig, int facing) {
  const RigidTransform cam_to_first = rig.poses[facing].inverse();
  Points3 P(3, 30);
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector3d local(40 * std::cos(i * 0.7), 50 * std::sin(i * 1.3),
                                600 + 5 * std::cos(i));
    P.col(i) = cam_to_first.apply(local);
  }
  return P;
}

TEST(ContourLandmarks, IbugJawLineIsTheContour) {
  const std::vector<bool> c = contourLandmarks("ibug68", 68);
  EXPECT_EQ(std::count(c.begin(), c.end(), true), 17);
  EXPECT_TRUE(c[0] && c[16] && !c[17]);
  const std::vector<bool> imm = contourLandmarks("imm58", 58);
  EXPECT_EQ(std::count(imm.begin(), imm.end(), true), 13);
  const std::vector<bool> none = contourLandmarks("custom5", 5);
  EXPECT_EQ(std::count(none.begin(), none.end(), true), 0);
}

TEST(ContourLandmarks, MostFrontalCameraFollowsTheFace) {
  const Rig rig = threeCameras();
  const std::vector<bool> all(3, true);
  for (int facing = 0; facing < 3; ++facing)
    EXPECT_EQ(mostFrontalCamera(rig, faceFacing(rig, facing), all), facing);
  EXPECT_EQ(mostFrontalCamera(rig, faceFacing(rig, 1), {true, false, true}) != 1, true);
}

TEST(ContourLandmarks, SlidViewIsNotUsed) {
  const Rig rig = threeCameras();
  const Eigen::Vector3d X = rig.poses[1].inverse().apply(Eigen::Vector3d(60, 20, 590));
  auto obs = observe(rig, X);
  // Camera 3 marks a different silhouette point. Only the part of a slide across the epipolar
  // lines (vertical for this horizontal rig) is visible to two views; along them it is a depth.
  *obs[2] += Eigen::Vector2d(0, 25);
  const TriangulatedPoint all = triangulatePoint(rig, obs);
  const ContourTriangulation ct = triangulateContourLandmark(rig, obs, all, 1, 3.0, {});
  EXPECT_EQ(ct.slid, 1);
  EXPECT_FALSE(ct.used[2]);
  EXPECT_TRUE(ct.used[0] && ct.used[1]);
  EXPECT_LT((ct.point.X - X).norm(), 1e-6);            // from the two agreeing views
  EXPECT_GT((all.X - X).norm(), 1.0);                  // while the all-view point is pulled away
  EXPECT_NEAR(ct.point.view_errors_px[2], 25.0, 1.0);  // still reported
}

TEST(ContourLandmarks, DepthIsRederivedWhenNoViewAgrees) {
  const Rig rig = threeCameras();
  const Eigen::Vector3d X = rig.poses[1].inverse().apply(Eigen::Vector3d(60, 20, 590));
  auto obs = observe(rig, X);
  obs[2].reset();
  *obs[0] += Eigen::Vector2d(0, -30);
  const TriangulatedPoint all = triangulatePoint(rig, obs);
  const ContourTriangulation ct = triangulateContourLandmark(rig, obs, all, 1, 3.0, {});
  EXPECT_EQ(ct.slid, 1);
  EXPECT_EQ(ct.point.views, 1);
  // On the reference ray (exact in camera 2), at the all-view depth in camera 2.
  EXPECT_LT(ct.point.view_errors_px[1], 1e-6);
  EXPECT_NEAR(rig.poses[1].apply(ct.point.X).z(), rig.poses[1].apply(all.X).z(), 1e-6);
}

TEST(ContourLandmarks, AgreeingViewsKeepTheOrdinaryTriangulation) {
  const Rig rig = threeCameras();
  const Eigen::Vector3d X = rig.poses[1].inverse().apply(Eigen::Vector3d(-40, 10, 610));
  const auto obs = observe(rig, X);
  const TriangulatedPoint all = triangulatePoint(rig, obs);
  const ContourTriangulation ct = triangulateContourLandmark(rig, obs, all, 1, 3.0, {});
  EXPECT_EQ(ct.slid, 0);
  EXPECT_EQ(ct.point.views, 3);
  EXPECT_LT((ct.point.X - X).norm(), 1e-6);
}

TEST(ContourLandmarks, SlideAlongTheEpipolarLineBecomesDepth) {
  // The limit of any two-view check: a horizontal slide in a horizontal rig is a disparity.
  const Rig rig = threeCameras();
  const Eigen::Vector3d X = rig.poses[1].inverse().apply(Eigen::Vector3d(60, 20, 590));
  auto obs = observe(rig, X);
  obs[2].reset();
  *obs[0] += Eigen::Vector2d(-20, 0);
  const TriangulatedPoint all = triangulatePoint(rig, obs);
  const ContourTriangulation ct = triangulateContourLandmark(rig, obs, all, 1, 3.0, {});
  EXPECT_EQ(ct.slid, 0);
  EXPECT_LT(ct.point.rms_px, 0.5);
  EXPECT_GT((ct.point.X - X).norm(), 5.0);  // the slide went into the depth
}

}  // namespace
}  // namespace aam25d
