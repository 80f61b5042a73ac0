#include "fitter/internal/shape2d.h"

#include <Eigen/LU>
#include <cmath>

#include "common/error.h"

namespace aam25d {

Eigen::VectorXd stackedPoints2d(const std::vector<Eigen::Vector2d>& points) {
  const int v = static_cast<int>(points.size());
  Eigen::VectorXd s(2 * v);
  for (int k = 0; k < v; ++k) {
    s[k] = points[k].x();
    s[v + k] = points[k].y();
  }
  return s;
}

// The basis columns are s0 / |s0|, s0 rotated by 90 degrees / |s0|, and the unit shifts
// 1 / sqrt(v) in x and y (builder/shape_model_2d), so q maps to a = q1 / |s0|, b = q2 / |s0|,
// t = (q3, q4) / sqrt(v). Reading the norms off the basis keeps this independent of how the
// builder scaled it.
Similarity2d similarityOf(const ShapeModel2D& pdm, const Eigen::Vector4d& q) {
  const double s0_norm = pdm.s0.norm();
  const double root_v = std::sqrt(static_cast<double>(pdm.vertexCount()));
  const double a = q[0] / s0_norm, b = q[1] / s0_norm;
  Similarity2d N;
  N.A << 1 + a, -b, b, 1 + a;
  N.t << q[2] / root_v, q[3] / root_v;
  return N;
}

Eigen::Vector4d similarityParameters(const ShapeModel2D& pdm, const Similarity2d& N) {
  const double s0_norm = pdm.s0.norm();
  const double root_v = std::sqrt(static_cast<double>(pdm.vertexCount()));
  // A is a scaled rotation: a = A00 - 1, b = A10 (the mean of the two readings of each).
  const double a = 0.5 * (N.A(0, 0) + N.A(1, 1)) - 1, b = 0.5 * (N.A(1, 0) - N.A(0, 1));
  return {a * s0_norm, b * s0_norm, N.t.x() * root_v, N.t.y() * root_v};
}

Similarity2d similarityOnto(const std::vector<Eigen::Vector2d>& from,
                            const std::vector<Eigen::Vector2d>& to) {
  const size_t n = from.size();
  if (n != to.size() || n < 2) throw Error("similarity: " + std::to_string(n) + " points");
  Eigen::Vector2d from_mean = Eigen::Vector2d::Zero(), to_mean = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < n; ++i) {
    from_mean += from[i] / n;
    to_mean += to[i] / n;
  }
  // A = [c -d; d c] minimises sum |A a_i - b_i|^2 over the centred points.
  double c = 0, d = 0, norm = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = from[i] - from_mean, b = to[i] - to_mean;
    c += a.dot(b);
    d += a.x() * b.y() - a.y() * b.x();
    norm += a.squaredNorm();
  }
  if (!(norm > 0)) throw Error("similarity: the points coincide");
  Similarity2d N;
  N.A << c / norm, -d / norm, d / norm, c / norm;
  N.t = to_mean - N.A * from_mean;
  return N;
}

std::vector<Eigen::Vector2d> shapeInstance2d(const ShapeModel2D& pdm, const Eigen::VectorXd& p,
                                             const Eigen::Vector4d& q) {
  if (p.size() != 0 && p.size() != pdm.modeCount())
    throw Error("2D shape instance: " + std::to_string(p.size()) + " parameters for " +
                std::to_string(pdm.modeCount()) + " modes");
  const Eigen::VectorXd s = p.size() ? Eigen::VectorXd(pdm.s0 + pdm.phi * p) : pdm.s0;
  const Similarity2d N = similarityOf(pdm, q);
  const int v = pdm.vertexCount();
  std::vector<Eigen::Vector2d> out(v);
  for (int k = 0; k < v; ++k) out[k] = N.apply(Eigen::Vector2d(s[k], s[v + k]));
  return out;
}

Shape2dParameters shapeParameters2d(const ShapeModel2D& pdm,
                                    const std::vector<Eigen::Vector2d>& points, bool with_shape) {
  const int v = pdm.vertexCount();
  if (static_cast<int>(points.size()) != v)
    throw Error("2D shape parameters: " + std::to_string(points.size()) + " points for a " +
                std::to_string(v) + "-vertex model");
  Shape2dParameters out;
  const Eigen::VectorXd x = stackedPoints2d(points);
  out.q = pdm.similarity.transpose() * (x - pdm.s0);
  out.p = Eigen::VectorXd::Zero(pdm.modeCount());
  if (!with_shape) return out;
  const Similarity2d N = similarityOf(pdm, out.q);
  const Eigen::Matrix2d Ainv = N.A.inverse();
  Eigen::VectorXd back(2 * v);
  for (int k = 0; k < v; ++k) {
    const Eigen::Vector2d y = Ainv * (points[k] - N.t);
    back[k] = y.x();
    back[v + k] = y.y();
  }
  out.p = pdm.phi.transpose() * (back - pdm.s0);
  return out;
}

}  // namespace aam25d
