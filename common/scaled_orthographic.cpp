#include "common/scaled_orthographic.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

#include "common/camera.h"
#include "common/error.h"

namespace aam25d {

std::vector<Eigen::Vector2d> ScaledOrthographic::project(const Points3& X) const {
  const Eigen::Matrix<double, 2, 3> M = rows();
  std::vector<Eigen::Vector2d> out(X.cols());
  for (Eigen::Index k = 0; k < X.cols(); ++k) out[k] = M * X.col(k) + t;
  return out;
}

ScaledOrthographic nearestScaledOrthographic(const Eigen::Matrix<double, 2, 3>& M,
                                             const Eigen::Vector2d& t) {
  const Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>> svd(
      M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  ScaledOrthographic c;
  c.scale = 0.5 * (svd.singularValues()[0] + svd.singularValues()[1]);
  const Eigen::Matrix<double, 2, 3> rows = svd.matrixU() * svd.matrixV().leftCols<2>().transpose();
  c.R.row(0) = rows.row(0);
  c.R.row(1) = rows.row(1);
  c.R.row(2) = rows.row(0).cross(rows.row(1));
  c.t = t;
  return c;
}

ScaledOrthographic fitScaledOrthographic(const Points3& X,
                                         const std::vector<Eigen::Vector2d>& image) {
  const Eigen::Index n = X.cols();
  if (n < 4 || static_cast<Eigen::Index>(image.size()) != n)
    throw Error("scaled-orthographic fit: " + std::to_string(image.size()) + " image points for " +
                std::to_string(n) + " 3D points (at least 4 needed)");
  // The affine camera: centred points, x - mean = M (X - mean).
  const Eigen::Vector3d Xm = X.rowwise().mean();
  Eigen::Vector2d xm = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : image) xm += p;
  xm /= static_cast<double>(n);
  const Points3 Xc = X.colwise() - Xm;
  Eigen::Matrix2Xd xc(2, n);
  for (Eigen::Index k = 0; k < n; ++k) xc.col(k) = image[k] - xm;
  const Eigen::Matrix3d XXt = Xc * Xc.transpose();
  if (!(XXt.determinant() > 1e-12 * std::pow(XXt.trace(), 3)))
    throw Error("scaled-orthographic fit: the 3D points are (nearly) coplanar or collinear");
  const Eigen::Matrix<double, 2, 3> M = (xc * Xc.transpose()) * XXt.inverse();
  ScaledOrthographic c = nearestScaledOrthographic(M, Eigen::Vector2d::Zero());
  c.t = xm - c.rows() * Xm;

  // Gauss-Newton on R <- R (I + [w]x), scale, t: residual r_k = s P R X_k + t - x_k.
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    const Eigen::Matrix<double, 2, 3> PR = c.R.topRows<2>();
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Vector3d Xk = X.col(k);
      const Eigen::Vector2d r = c.scale * PR * Xk + c.t - image[k];
      Eigen::Matrix<double, 2, 6> J;
      J.leftCols<3>() = -c.scale * PR * crossMatrix(Xk);  // d(R (I + [w]x) X)/dw = -R [X]x
      J.col(3) = PR * Xk;
      J.rightCols<2>().setIdentity();
      H += J.transpose() * J;
      b -= J.transpose() * r;
    }
    const Eigen::Matrix<double, 6, 1> d = H.ldlt().solve(b);
    if (!d.allFinite()) break;
    const Eigen::Vector3d w = d.head<3>();
    if (w.norm() > 0) c.R = c.R * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    c.scale += d[3];
    c.t += d.tail<2>();
    if (d.norm() < 1e-12 * (1 + c.scale)) break;
  }
  return c;
}

}  // namespace aam25d
