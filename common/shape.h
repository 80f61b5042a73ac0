#pragma once
// Shape vectors follow the paper: s = (X1..Xv, Y1..Yv, Z1..Zv), millimetres.
#include <Eigen/Core>

namespace aam25d {

using Points3 = Eigen::Matrix3Xd;  // one column per vertex

inline Points3 shapeToPoints(const Eigen::VectorXd& s) {
  const Eigen::Index v = s.size() / 3;
  Points3 P(3, v);
  for (int k = 0; k < 3; ++k) P.row(k) = s.segment(k * v, v).transpose();
  return P;
}

inline Eigen::VectorXd pointsToShape(const Points3& P) {
  const Eigen::Index v = P.cols();
  Eigen::VectorXd s(3 * v);
  for (int k = 0; k < 3; ++k) s.segment(k * v, v) = P.row(k).transpose();
  return s;
}

}  // namespace aam25d
