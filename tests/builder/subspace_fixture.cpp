#include "subspace_fixture.h"

#include "common/thin_svd.h"

namespace aam25d::test {

double subspaceSine(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const Eigen::MatrixXd residual = b - a * (a.transpose() * b);
  return singularValues(residual)(0);
}

}  // namespace aam25d::test
