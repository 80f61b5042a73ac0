#include "builder/shape_pca.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "common/error.h"

namespace aam25d {
namespace {

TEST(ShapePca, RecoversModesAndVariances) {
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 1);
  const int v = 15, N = 4000;
  Eigen::MatrixXd basis = Eigen::MatrixXd::NullaryExpr(3 * v, 2, [&] { return n(rng); });
  basis = Eigen::HouseholderQR<Eigen::MatrixXd>(basis).householderQ() *
          Eigen::MatrixXd::Identity(3 * v, 2);
  const Eigen::VectorXd mean = Eigen::VectorXd::NullaryExpr(3 * v, [&] { return 20 * n(rng); });
  std::vector<Points3> shapes;
  for (int i = 0; i < N; ++i)
    shapes.push_back(shapeToPoints(mean + basis * Eigen::Vector2d(5 * n(rng), 2 * n(rng))));
  const ShapePcaResult pca = shapePca(shapes, {0.999, -1});
  ASSERT_EQ(pca.model.modeCount(), 2);
  EXPECT_NEAR(std::sqrt(pca.model.variances[0]), 5.0, 0.2);
  EXPECT_NEAR(std::sqrt(pca.model.variances[1]), 2.0, 0.1);
  EXPECT_NEAR(std::abs(pca.model.phi.col(0).dot(basis.col(0))), 1.0, 1e-3);
  EXPECT_LT((pca.model.phi.transpose() * pca.model.phi - Eigen::Matrix2d::Identity()).norm(),
            1e-10);
  EXPECT_NEAR(pca.variance_kept, 1.0, 1e-9);
}

TEST(ShapePca, KeepsTheRequestedFractionAndMaximum) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  std::vector<Points3> shapes;
  for (int i = 0; i < 50; ++i)
    shapes.push_back(Points3::NullaryExpr(3, 10, [&] { return n(rng); }));
  const ShapePcaResult all = shapePca(shapes, {0.95, -1});
  EXPECT_GE(all.variance_kept, 0.95);
  const ShapePcaResult fewer = shapePca(shapes, {0.95, 3});
  EXPECT_EQ(fewer.model.modeCount(), 3);
  EXPECT_LT(fewer.variance_kept, all.variance_kept);
  EXPECT_THROW(shapePca(shapes, {1.5, -1}), Error);
}

}  // namespace
}  // namespace aam25d
