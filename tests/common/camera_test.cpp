#include "common/camera.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace aam25d {
namespace {

Camera makeCamera() {
  Camera c;
  c.K << 1200, 0.5, 512, 0, 1190, 384, 0, 0, 1;
  c.D.resize(5);
  c.D << -0.12, 0.08, 0.001, -0.0015, -0.01;
  c.width = 1024;
  c.height = 768;
  return c;
}

TEST(Camera, UndistortInvertsDistort) {
  const Camera c = makeCamera();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d xn(u(rng), u(rng));
    const Eigen::Vector2d back = undistortNormalized(c.D, distortNormalized(c.D, xn));
    EXPECT_LT((back - xn).norm(), 1e-10);
  }
}

TEST(Camera, PixelToNormalizedInvertsProjection) {
  const Camera c = makeCamera();
  const Eigen::Vector3d X(35, -20, 600);
  const Eigen::Vector2d px = projectPoint(c, X);
  const Eigen::Vector2d xn = pixelToNormalized(c, px);
  EXPECT_NEAR(xn.x(), X.x() / X.z(), 1e-10);
  EXPECT_NEAR(xn.y(), X.y() / X.z(), 1e-10);
}

TEST(Camera, NoDistortionIsPinhole) {
  Camera c = makeCamera();
  c.D.setZero();
  const Eigen::Vector3d X(10, 20, 500);
  const Eigen::Vector3d p = c.K * X;
  EXPECT_LT((projectPoint(c, X) - p.head<2>() / p.z()).norm(), 1e-12);
  EXPECT_FALSE(c.hasDistortion());
}

TEST(RigidTransform, InverseAndComposition) {
  RigidTransform a{Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(),
                   Eigen::Vector3d(1, -2, 30)};
  const Eigen::Vector3d X(4, 5, 6);
  EXPECT_LT(((a.inverse() * a).apply(X) - X).norm(), 1e-12);
  EXPECT_LT(((a * a).apply(X) - a.apply(a.apply(X))).norm(), 1e-12);
}

}  // namespace
}  // namespace aam25d
