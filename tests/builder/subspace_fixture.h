#pragma once
// Comparing the spans of appearance modes in the builder's tests.
#include <Eigen/Core>

namespace aam25d::test {

// The sine of the largest principal angle between the column spans of orthonormal a and b.
double subspaceSine(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

}  // namespace aam25d::test
