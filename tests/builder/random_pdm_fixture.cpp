#include "random_pdm_fixture.h"

#include <Eigen/Dense>
#include <cmath>

#include "common/pdm.h"
#include "common/shape.h"

namespace aam25d::test {

ShapeModel randomPdm(std::mt19937& rng, int v, int n) {
  std::uniform_real_distribution<double> u(-1, 1);
  Points3 mean(3, v);
  for (int i = 0; i < v; ++i) {
    const double x = 70 * u(rng), y = 80 * u(rng);
    mean.col(i) << x, y, 60 * (x * x / (70.0 * 70.0) + 0.3 * y * y / (80.0 * 80.0));
  }
  mean = mean.colwise() - mean.rowwise().mean();
  ShapeModel pdm;
  pdm.s0 = pointsToShape(mean);
  // Tangent space of the similarity motions at the mean: 3 translations, 3 rotations, scale.
  Eigen::MatrixXd similarity(3 * v, 7);
  for (int k = 0; k < 3; ++k) {
    Points3 T = Points3::Zero(3, v);
    T.row(k).setOnes();
    similarity.col(k) = pointsToShape(T);
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();
    axis[k] = 1;
    Points3 rotated(3, v);
    for (int i = 0; i < v; ++i) rotated.col(i) = axis.cross(Eigen::Vector3d(mean.col(i)));
    similarity.col(3 + k) = pointsToShape(rotated);
  }
  similarity.col(6) = pdm.s0;
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd basis(3 * v, 7 + n);
  basis.leftCols(7) = similarity;
  for (int j = 0; j < n; ++j)
    for (int r = 0; r < 3 * v; ++r) basis(r, 7 + j) = g(rng);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(basis);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(3 * v, 7 + n);
  pdm.phi = Q.rightCols(n);
  pdm.variances.resize(n);
  for (int j = 0; j < n; ++j) pdm.variances[j] = std::pow(20.0 / (j + 1), 2);  // mm^2
  return pdm;
}

}  // namespace aam25d::test
