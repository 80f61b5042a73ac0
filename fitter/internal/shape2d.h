#pragma once
// The 2D AAM's shape geometry (Matthews and Baker 2004, section 4.2): instances
// N(s0 + Phi p; q) of a ShapeModel2D, the similarity N as a 2x2 matrix plus a shift, and the
// parameters of given landmarks. Because `similarity` and `phi` are orthonormal and orthogonal
// to each other, the parameters of a shape follow from projections (no iterative solve).
#include <Eigen/Core>
#include <vector>

#include "common/model.h"

namespace aam25d {

struct Similarity2d {
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();  // (1 + a) I + b [0 -1; 1 0]
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  Eigen::Vector2d apply(const Eigen::Vector2d& x) const { return A * x + t; }
};

// Points, one per vertex, as a 2D shape vector (x1..xv, y1..yv).
Eigen::VectorXd stackedPoints2d(const std::vector<Eigen::Vector2d>& points);

// N(x; q) from q (the similarity basis' coefficients) and back.
Similarity2d similarityOf(const ShapeModel2D& pdm, const Eigen::Vector4d& q);
Eigen::Vector4d similarityParameters(const ShapeModel2D& pdm, const Similarity2d& N);

// The least-squares similarity x -> A x + t taking `from` onto `to` (same length, at least 2 not
// all coincident; Error otherwise).
Similarity2d similarityOnto(const std::vector<Eigen::Vector2d>& from,
                            const std::vector<Eigen::Vector2d>& to);

// The image positions of the vertices, N(s0 + Phi p; q); p empty: the mean shape.
std::vector<Eigen::Vector2d> shapeInstance2d(const ShapeModel2D& pdm, const Eigen::VectorXd& p,
                                             const Eigen::Vector4d& q);

struct Shape2dParameters {
  Eigen::Vector4d q = Eigen::Vector4d::Zero();
  Eigen::VectorXd p;
};

// The parameters whose instance is nearest to `points` (one per vertex): q from the projection
// of the points on the similarity basis (exact: N(s0 + Phi p) - s0 = (N(s0) - s0) + A Phi p, and
// A Phi p is orthogonal to that basis), then p = Phi^T (N^-1(points) - s0). With `with_shape`
// false, p is zero (the mean shape placed by the least-squares similarity).
Shape2dParameters shapeParameters2d(const ShapeModel2D& pdm,
                                    const std::vector<Eigen::Vector2d>& points,
                                    bool with_shape = true);

}  // namespace aam25d
