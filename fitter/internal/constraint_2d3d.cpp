#include "fitter/internal/constraint_2d3d.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

#include "common/camera.h"
#include "common/error.h"
#include "fitter/internal/shape2d.h"

namespace aam25d {
namespace {

// Rows k (x) and v + k (y) of a stacked 2D matrix.
Eigen::Matrix<double, 2, Eigen::Dynamic> vertexRows(const Eigen::MatrixXd& M, int v, int k) {
  Eigen::Matrix<double, 2, Eigen::Dynamic> out(2, M.cols());
  out.row(0) = M.row(k);
  out.row(1) = M.row(v + k);
  return out;
}

}  // namespace

Points3 shape3dInstance(const ShapeModel& shape3d, const Eigen::VectorXd& p3) {
  return shapeToPoints(p3.size() ? Eigen::VectorXd(shape3d.s0 + shape3d.phi * p3) : shape3d.s0);
}

int constraintParameterCount(const ShapeModel& shape3d) { return shape3d.modeCount() + 6; }

Eigen::VectorXd constraintResidual(const ShapeModel& shape3d,
                                   const std::vector<Eigen::Vector2d>& shape2d,
                                   const Shape3dState& state) {
  const int v = shape3d.vertexCount();
  if (static_cast<int>(shape2d.size()) != v)
    throw Error("2D+3D constraint: " + std::to_string(shape2d.size()) + " 2D vertices for a " +
                std::to_string(v) + "-vertex 3D shape model");
  return stackedPoints2d(shape2d) -
         stackedPoints2d(state.camera.project(shape3dInstance(shape3d, state.p3)));
}

Eigen::MatrixXd constraintJacobian3d(const ShapeModel& shape3d, const Shape3dState& state) {
  const int v = shape3d.vertexCount(), n3 = shape3d.modeCount();
  const Points3 X = shape3dInstance(shape3d, state.p3);
  const Eigen::Matrix<double, 2, 3> PR = state.camera.R.topRows<2>();
  const double s = state.camera.scale;
  Eigen::MatrixXd J(2 * v, n3 + 6);
  for (int k = 0; k < v; ++k) {
    Eigen::Matrix<double, 3, Eigen::Dynamic> phi_k(3, n3);
    for (int c = 0; c < 3; ++c) phi_k.row(c) = shape3d.phi.row(c * v + k);
    Eigen::Matrix<double, 2, Eigen::Dynamic> Jk(2, n3 + 6);
    Jk.leftCols(n3) = s * PR * phi_k;
    Jk.middleCols(n3, 3) = -s * PR * crossMatrix(X.col(k));  // R (I + [w]x) X = R X - R [X]x w
    Jk.col(n3 + 3) = PR * X.col(k);
    Jk.rightCols(2).setIdentity();
    // F = s2d - P: the minus sign.
    J.row(k) = -Jk.row(0);
    J.row(v + k) = -Jk.row(1);
  }
  return J;
}

Eigen::MatrixXd updateJacobian2d(const FitModel& fm, const std::vector<Eigen::Vector2d>& shape2d) {
  const ShapeModel2D& pdm = fm.model().pdm2d;
  const int v = pdm.vertexCount(), n = pdm.modeCount(), P = 4 + n;
  Eigen::MatrixXd S(2 * v, P);
  S << pdm.similarity, pdm.phi;
  // The composition (composeInverseIncrement) is linear in dr: vertex k goes to the mean of its
  // triangles' affine maps D_t E_t^-1 applied to s0_k - S_k dr.
  const std::vector<Eigen::Vector3i>& tris = fm.frame().triangles;
  auto base = [&](int k) { return Eigen::Vector2d(pdm.s0[k], pdm.s0[v + k]); };
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2 * v, P);  // d composed / d dr
  for (int k = 0; k < v; ++k) {
    Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
    int count = 0;
    for (int t : fm.vertexTriangles()[k]) {
      const Eigen::Vector3i& tri = tris[t];
      Eigen::Matrix2d E, D;
      E << base(tri[1]) - base(tri[0]), base(tri[2]) - base(tri[0]);
      if (std::abs(E.determinant()) < 1e-12) continue;
      D << shape2d[tri[1]] - shape2d[tri[0]], shape2d[tri[2]] - shape2d[tri[0]];
      A += D * E.inverse();
      ++count;
    }
    if (!count) continue;  // such a vertex keeps its position (composeInverseIncrement)
    const Eigen::Matrix<double, 2, Eigen::Dynamic> Ck = -(A / count) * vertexRows(S, v, k);
    C.row(k) = Ck.row(0);
    C.row(v + k) = Ck.row(1);
  }
  // The read-back and the instance, g(x) = N(s0 + Phi Phi^T (N^-1(x) - s0); q(x)) with
  // q(x) = similarity^T (x - s0), differentiated along each column of C.
  const Shape2dParameters r = shapeParameters2d(pdm, shape2d);
  const Similarity2d N = similarityOf(pdm, r.q);
  const Eigen::Matrix2d Ainv = N.A.inverse();
  const double s0_norm = pdm.s0.norm(), root_v = std::sqrt(static_cast<double>(v));
  Eigen::VectorXd y(2 * v);  // N^-1(x)
  for (int k = 0; k < v; ++k) {
    const Eigen::Vector2d yk = Ainv * (shape2d[k] - N.t);
    y[k] = yk.x();
    y[v + k] = yk.y();
  }
  const Eigen::VectorXd z = pdm.s0 + pdm.phi * r.p;
  Eigen::MatrixXd G(2 * v, P);
  for (int j = 0; j < P; ++j) {
    const Eigen::VectorXd dx = C.col(j);
    const Eigen::Vector4d dq = pdm.similarity.transpose() * dx;
    const double da = dq[0] / s0_norm, db = dq[1] / s0_norm;
    Eigen::Matrix2d dA;
    dA << da, -db, db, da;
    const Eigen::Vector2d dt(dq[2] / root_v, dq[3] / root_v);
    Eigen::VectorXd dy(2 * v);
    for (int k = 0; k < v; ++k) {
      const Eigen::Vector2d d =
          Ainv * (Eigen::Vector2d(dx[k], dx[v + k]) - dA * Eigen::Vector2d(y[k], y[v + k]) - dt);
      dy[k] = d.x();
      dy[v + k] = d.y();
    }
    const Eigen::VectorXd dz = pdm.phi * (pdm.phi.transpose() * dy);
    for (int k = 0; k < v; ++k) {
      const Eigen::Vector2d dg =
          dA * Eigen::Vector2d(z[k], z[v + k]) + N.A * Eigen::Vector2d(dz[k], dz[v + k]) + dt;
      G(k, j) = dg.x();
      G(v + k, j) = dg.y();
    }
  }
  return G;
}

void apply3dIncrement(const Eigen::VectorXd& d, Shape3dState* state) {
  const int n3 = static_cast<int>(state->p3.size());
  if (d.size() != n3 + 6) throw Error("2D+3D constraint: wrong increment size");
  state->p3 += d.head(n3);
  const Eigen::Vector3d w = d.segment<3>(n3);
  if (w.norm() > 0)
    state->camera.R =
        state->camera.R * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  state->camera.scale += d[n3 + 3];
  state->camera.t += d.tail<2>();
}

Shape3dState fitShape3dToPoints(const ShapeModel& shape3d,
                                const std::vector<Eigen::Vector2d>& points, double landmark_sd) {
  const int v = shape3d.vertexCount(), n3 = shape3d.modeCount();
  if (static_cast<int>(points.size()) != v)
    throw Error("2D+3D start: " + std::to_string(points.size()) + " points for a " +
                std::to_string(v) + "-vertex 3D shape model");
  Shape3dState st;
  st.p3 = Eigen::VectorXd::Zero(n3);
  st.camera = fitScaledOrthographic(shape3dInstance(shape3d, st.p3), points);
  // Gauss-Newton on theta with a Gaussian prior on p3: ||F||^2 + sd^2 sum p3_i^2 / var_i.
  const Eigen::VectorXd precision =
      (landmark_sd * landmark_sd) * shape3d.variances.cwiseMax(1e-12).cwiseInverse();
  for (int it = 0; it < 30 && n3 > 0; ++it) {
    const Eigen::MatrixXd J = constraintJacobian3d(shape3d, st);
    const Eigen::VectorXd F = constraintResidual(shape3d, points, st);
    Eigen::MatrixXd H = J.transpose() * J;
    Eigen::VectorXd b = -J.transpose() * F;
    H.diagonal().head(n3) += precision;
    b.head(n3) -= precision.cwiseProduct(st.p3);
    const Eigen::VectorXd d = H.ldlt().solve(b);
    if (!d.allFinite()) break;
    apply3dIncrement(d, &st);
    if (d.norm() < 1e-10 * (1 + st.p3.norm())) break;
  }
  return st;
}

}  // namespace aam25d
