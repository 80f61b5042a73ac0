#include "builder/gpa.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace aam25d {
namespace {

Eigen::Matrix3d randomRotation(std::mt19937& rng, double max_angle) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(-max_angle, max_angle);
  return Eigen::AngleAxisd(u(rng), Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized())
      .toRotationMatrix();
}

TEST(Gpa, RemovesSimilarityTransformsExactly) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0, 30);
  Points3 base(3, 20);
  for (int i = 0; i < 20; ++i) base.col(i) = Eigen::Vector3d(n(rng), n(rng), 0.3 * n(rng));
  base = base.colwise() - base.rowwise().mean();
  std::vector<Points3> shapes;
  double mean_size = 0;
  for (int k = 0; k < 8; ++k) {
    const double scale = 0.8 + 0.05 * k;
    const Eigen::Matrix3d R = randomRotation(rng, 1.0);
    const Eigen::Vector3d t(n(rng), n(rng), 600 + n(rng));
    shapes.push_back(((scale * R) * base).colwise() + t);
    mean_size += scale * base.norm() / 8;
  }
  const GpaResult gpa = generalisedProcrustes(shapes);
  EXPECT_NEAR(gpa.mean.norm(), mean_size, 1e-6);
  EXPECT_LT(alignSimilarity(gpa.mean, base).cwiseAbs().maxCoeff(), 1e6);  // finite
  // Every aligned shape equals the mean (no deformation in the data).
  for (const Points3& a : gpa.aligned) EXPECT_LT((a - gpa.mean).norm(), 1e-6);
  // The recorded poses and scales map the aligned shape back to the input.
  for (size_t i = 0; i < shapes.size(); ++i) {
    const Points3 back =
        (gpa.scales[i] * (gpa.poses[i].R * gpa.aligned[i])).colwise() + gpa.poses[i].t;
    EXPECT_LT((back - shapes[i]).cwiseAbs().maxCoeff(), 1e-6);
  }
}

TEST(Gpa, OptimalRotationNeverReflects) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  Points3 a(3, 10);
  for (int i = 0; i < 10; ++i) a.col(i) = Eigen::Vector3d(n(rng), n(rng), n(rng));
  Points3 mirrored = a;
  mirrored.row(0) *= -1;
  EXPECT_NEAR(optimalRotation(a, mirrored).determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace aam25d
