#include "builder/expression_shapes.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "common/error.h"

namespace aam25d {
namespace {

Camera testCamera() {
  Camera c;
  c.K << 1500, 0, 319.5, 0, 1500, 239.5, 0, 0, 1;
  c.width = 640;
  c.height = 480;
  return c;
}

// 40 points on a face-sized curved patch (mm, z away from the viewer).
Points3 curvedFace(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Points3 X(3, 40);
  for (int i = 0; i < 40; ++i) {
    const double x = 60 * u(rng), y = 80 * u(rng);
    X.col(i) << x, y, 0.004 * x * x + 0.002 * y * y + 2 * u(rng);
  }
  return X;
}

Landmarks2D observed(const std::vector<Eigen::Vector2d>& points) {
  return {points, "", "synthetic"};
}

struct Scene {
  Points3 neutral;      // the person's reconstructed shape (its own frame)
  RigidTransform pose;  // its frame -> the expression image's camera
  Points3 expression;   // the expression in the camera frame: some points moved sideways
  std::vector<Eigen::Vector2d> landmarks;  // the expression's image
  std::vector<bool> contour;
  std::vector<int> moved;
};

// The expression moves 8 points ("the mouth") across the image plane at their depth, by 4-8 mm:
// what the lifting models exactly. Points 0-5 are contour points.
Scene makeScene(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Scene s;
  s.neutral = curvedFace(rng);
  s.pose.R = (Eigen::AngleAxisd(0.15 * u(rng), Eigen::Vector3d::UnitY()) *
              Eigen::AngleAxisd(0.1 * u(rng), Eigen::Vector3d::UnitX()))
                 .toRotationMatrix();
  s.pose.t = Eigen::Vector3d(20 * u(rng), 10 * u(rng), 900 + 100 * u(rng));
  s.contour.assign(40, false);
  for (int i = 0; i < 6; ++i) s.contour[i] = true;
  s.moved = {30, 31, 32, 33, 34, 35, 36, 37};
  s.expression.resize(3, 40);
  for (int i = 0; i < 40; ++i) s.expression.col(i) = s.pose.apply(s.neutral.col(i));
  for (int i : s.moved) {
    s.expression.col(i) +=
        Eigen::Vector3d(4 + 4 * std::abs(u(rng)), 4 * u(rng), 0);  // at its depth
  }
  for (int i = 0; i < 40; ++i)
    s.landmarks.push_back(projectPoint(testCamera(), s.expression.col(i)));
  return s;
}

// A deformation across the image plane is recovered exactly: the pose from the points that kept
// their place (the moved ones dropped after the first pose), every point at its true depth.
TEST(ExpressionShapes, LiftsAnInPlaneExpressionExactly) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Scene s = makeScene(seed);
    const LiftedShape l = liftOntoDepth(s.neutral, testCamera(), observed(s.landmarks), s.contour);
    EXPECT_LT((l.shape - s.expression).cwiseAbs().maxCoeff(), 1e-6) << "seed " << seed;
    EXPECT_LT((l.pose.R - s.pose.R).norm(), 1e-8);
    EXPECT_LT((l.pose.t - s.pose.t).norm(), 1e-5);
    EXPECT_LT(l.pose_rms_px, 1e-6);
    EXPECT_LE(l.pose_points, 40 - 6 - static_cast<int>(s.moved.size()));
    EXPECT_GE(l.pose_points, 6);
  }
}

// Noise on the landmarks: the lifted points stay near the truth (the depth is the posed shape's
// own, so a landmark's error moves its point by about noise x depth / focal length).
TEST(ExpressionShapes, NoisyLandmarksLiftNearTheTruth) {
  const Scene s = makeScene(7);
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 0.5);
  std::vector<Eigen::Vector2d> noisy = s.landmarks;
  for (Eigen::Vector2d& p : noisy) p += Eigen::Vector2d(g(rng), g(rng));
  const LiftedShape l = liftOntoDepth(s.neutral, testCamera(), observed(noisy), s.contour);
  const double mm_per_px = s.pose.t.z() / 1500;
  // Each coordinate within 4 sigmas of the pixel noise in mm, plus the depth error the noisy
  // pose gives (a few mm at most on a 900 mm distance).
  const Eigen::ArrayXd error = (l.shape - s.expression).colwise().norm().array();
  EXPECT_LT(error.mean(), 3 * 0.5 * mm_per_px + 1.0);
  EXPECT_LT(l.pose_rms_px, 1.0);
}

TEST(ExpressionShapes, TooFewPointsToPoseAreAnError) {
  const Scene s = makeScene(2);
  std::vector<bool> all_contour(40, true);
  for (int i = 0; i < 5; ++i) all_contour[10 + i] = false;  // 5 points left off the contour
  EXPECT_THROW(liftOntoDepth(s.neutral, testCamera(), observed(s.landmarks), all_contour), Error);
  std::vector<Eigen::Vector2d> short_list(s.landmarks.begin(), s.landmarks.end() - 1);
  EXPECT_THROW(liftOntoDepth(s.neutral, testCamera(), observed(short_list), s.contour), Error);
}

}  // namespace
}  // namespace aam25d
