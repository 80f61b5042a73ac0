#include "datasets/experiment_measures.h"

#include <cmath>

#include "common/error.h"

namespace aam25d {

double shapeRms3d(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  if (a.cols() != b.cols() || a.cols() == 0)
    throw Error("shapeRms3d: the shapes have " + std::to_string(a.cols()) + " and " +
                std::to_string(b.cols()) + " vertices");
  return std::sqrt((a - b).colwise().squaredNorm().mean());
}

Eigen::VectorXd standardDeviations(const Eigen::VectorXd& variances) {
  return variances.cwiseSqrt();
}

}  // namespace aam25d
