#include "builder/shape_model_2d.h"

#include <cmath>

#include "common/error.h"
#include "common/thin_svd.h"

namespace aam25d {
namespace {

using Shape = Eigen::Matrix2Xd;  // 2 x v

Shape centred(const Shape& s) { return s.colwise() - s.rowwise().mean(); }

// The similarity (scaled rotation) that best maps centred `from` onto centred `to`, applied.
Shape alignedTo(const Shape& from, const Shape& to) {
  const double a = (from.array() * to.array()).sum();
  const double b =
      (from.row(0).array() * to.row(1).array() - from.row(1).array() * to.row(0).array()).sum();
  const double n = from.squaredNorm();
  Eigen::Matrix2d A;
  A << a, -b, b, a;
  return (A / n) * from;
}

Eigen::VectorXd stacked(const Shape& s) {
  Eigen::VectorXd x(2 * s.cols());
  x << s.row(0).transpose(), s.row(1).transpose();
  return x;
}

}  // namespace

ShapeModel2dResult buildShapeModel2d(const std::vector<std::vector<Eigen::Vector2d>>& shapes,
                                     const ShapePcaOptions& options) {
  if (shapes.size() < 2) throw Error("a 2D shape model needs at least two annotated images");
  const int v = static_cast<int>(shapes[0].size());
  if (v < 3) throw Error("a 2D shape model needs at least 3 landmarks");
  std::vector<Shape> X;
  double size = 0;
  for (const auto& s : shapes) {
    if (static_cast<int>(s.size()) != v)
      throw Error("the training shapes differ in landmark count");
    Shape m(2, v);
    for (int k = 0; k < v; ++k) m.col(k) = s[k];
    if (!m.allFinite()) throw Error("a training shape holds non-finite coordinates");
    X.push_back(centred(m));
    size += X.back().norm();
  }
  size /= X.size();
  if (!(size > 0)) throw Error("the training shapes are degenerate (all points coincide)");

  // Generalised Procrustes: align all to the mean, re-estimate it at a fixed size, repeat.
  Shape mean = X[0] * (size / X[0].norm());
  std::vector<Shape> aligned(X.size());
  for (int iter = 0; iter < 100; ++iter) {
    Shape next = Shape::Zero(2, v);
    for (size_t i = 0; i < X.size(); ++i) next += aligned[i] = alignedTo(X[i], mean);
    next = alignedTo(next, mean);
    next *= size / next.norm();
    const double change = (next - mean).norm();
    mean = next;
    if (change < 1e-9 * size) break;
  }
  for (size_t i = 0; i < X.size(); ++i) aligned[i] = alignedTo(X[i], mean);

  ShapeModel2dResult out;
  ShapeModel2D& pdm = out.pdm;
  pdm.s0 = stacked(mean);
  Eigen::VectorXd rotated(2 * v);
  rotated << -pdm.s0.tail(v), pdm.s0.head(v);
  pdm.similarity.setZero(2 * v, 4);
  pdm.similarity.col(0) = pdm.s0 / pdm.s0.norm();
  pdm.similarity.col(1) = rotated / rotated.norm();
  pdm.similarity.col(2).head(v).setConstant(1.0 / std::sqrt(v));
  pdm.similarity.col(3).tail(v).setConstant(1.0 / std::sqrt(v));

  // PCA of the residuals with the similarity span projected out (the tangent space), so that
  // the modes are orthogonal to the similarity basis as the inverse composition needs.
  Eigen::MatrixXd R(2 * v, aligned.size());
  for (size_t i = 0; i < aligned.size(); ++i) R.col(i) = stacked(aligned[i]) - pdm.s0;
  R -= pdm.similarity * (pdm.similarity.transpose() * R);
  const ThinSvd svd = thinSvd(R);
  const Eigen::VectorXd variances =
      svd.singular_values.array().square() / double(aligned.size() - 1);
  const double total = variances.sum();
  const Eigen::Index limit = options.max_modes >= 0
                                 ? std::min<Eigen::Index>(options.max_modes, variances.size())
                                 : variances.size();
  Eigen::Index keep = 0;
  double kept = 0;
  while (keep < limit && (total <= 0 || kept / total < options.variance_fraction - 1e-12) &&
         variances[keep] > 1e-12 * std::max(total, 1e-300)) {
    kept += variances[keep];
    ++keep;
  }
  pdm.phi = svd.u.leftCols(keep);
  // Re-orthogonalise against the similarity basis (rounding) and normalise.
  pdm.phi -= pdm.similarity * (pdm.similarity.transpose() * pdm.phi);
  for (Eigen::Index j = 0; j < keep; ++j) pdm.phi.col(j).normalize();
  pdm.variances = variances.head(keep);
  out.variance_kept = total > 0 ? kept / total : 1.0;
  return out;
}

}  // namespace aam25d
