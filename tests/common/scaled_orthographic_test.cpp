// The weak-perspective camera: projection, the nearest scaled-orthographic camera of an affine
// one, and the least-squares fit of a camera to rigid points.
#include "common/scaled_orthographic.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "common/error.h"

namespace aam25d {
namespace {

Points3 randomPoints(int n, std::mt19937& rng) {
  std::normal_distribution<double> g(0, 30);
  Points3 X(3, n);
  for (int k = 0; k < n; ++k) X.col(k) = Eigen::Vector3d(g(rng), g(rng), g(rng));
  return X;
}

TEST(ScaledOrthographic, NearestOfAScaledRotationIsItself) {
  ScaledOrthographic c;
  c.R = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
  c.scale = 2.5;
  c.t = {320, 240};
  const ScaledOrthographic n = nearestScaledOrthographic(c.rows(), c.t);
  EXPECT_NEAR((n.R - c.R).norm(), 0, 1e-12);
  EXPECT_NEAR(n.scale, 2.5, 1e-12);
  EXPECT_NEAR(n.R.determinant(), 1, 1e-12);
  // A sheared affine camera gets orthonormal rows of the mean length.
  Eigen::Matrix<double, 2, 3> M = c.rows();
  M(0, 1) += 0.2;
  const ScaledOrthographic s = nearestScaledOrthographic(M, c.t);
  EXPECT_NEAR((s.R * s.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR(s.scale, 2.5, 0.1);
}

TEST(ScaledOrthographic, FitRecoversTheCameraOfNoisyProjections) {
  std::mt19937 rng(7);
  const Points3 X = randomPoints(40, rng);
  ScaledOrthographic truth;
  truth.R = (Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 0.5).normalized())).toRotationMatrix();
  truth.scale = 3.2;
  truth.t = {300, 200};
  std::vector<Eigen::Vector2d> x = truth.project(X);
  EXPECT_NEAR((x[3] - (3.2 * truth.R.topRows<2>() * X.col(3) + truth.t)).norm(), 0, 1e-9);
  const ScaledOrthographic exact = fitScaledOrthographic(X, x);
  EXPECT_NEAR((exact.R - truth.R).norm(), 0, 1e-9);
  EXPECT_NEAR(exact.scale, truth.scale, 1e-9);
  EXPECT_NEAR((exact.t - truth.t).norm(), 0, 1e-7);
  std::normal_distribution<double> noise(0, 0.5);
  for (Eigen::Vector2d& p : x) p += Eigen::Vector2d(noise(rng), noise(rng));
  const ScaledOrthographic fit = fitScaledOrthographic(X, x);
  EXPECT_LT(Eigen::AngleAxisd(fit.R.transpose() * truth.R).angle(), 0.01);
  EXPECT_NEAR(fit.scale, truth.scale, 0.01);
}

TEST(ScaledOrthographic, RefusesTooFewOrCoplanarPoints) {
  std::mt19937 rng(3);
  Points3 X = randomPoints(10, rng);
  std::vector<Eigen::Vector2d> x(10, Eigen::Vector2d::Zero());
  EXPECT_THROW(fitScaledOrthographic(X.leftCols(3), {x.begin(), x.begin() + 3}), Error);
  X.row(2).setZero();
  EXPECT_THROW(fitScaledOrthographic(X, x), Error);
}

}  // namespace
}  // namespace aam25d
