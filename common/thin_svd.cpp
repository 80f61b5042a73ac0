#include "common/thin_svd.h"

#include <Eigen/SVD>

namespace aam25d {

ThinSvd thinSvd(const Eigen::MatrixXd& a) {
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU);
  return {svd.matrixU(), svd.singularValues()};
}

Eigen::VectorXd singularValues(const Eigen::MatrixXd& a) {
  return Eigen::BDCSVD<Eigen::MatrixXd>(a).singularValues();
}

}  // namespace aam25d
