#include "common/camera.h"

#include <Eigen/Dense>

namespace aam25d {

namespace {
double coeff(const Eigen::VectorXd& D, int i) { return i < D.size() ? D[i] : 0.0; }
}  // namespace

Eigen::Vector2d distortNormalized(const Eigen::VectorXd& D, const Eigen::Vector2d& xn) {
  const double k1 = coeff(D, 0), k2 = coeff(D, 1), p1 = coeff(D, 2), p2 = coeff(D, 3);
  const double k3 = coeff(D, 4), k4 = coeff(D, 5), k5 = coeff(D, 6), k6 = coeff(D, 7);
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

Eigen::Vector2d undistortNormalized(const Eigen::VectorXd& D, const Eigen::Vector2d& xd) {
  if (D.size() == 0 || D.cwiseAbs().maxCoeff() == 0.0) return xd;
  Eigen::Vector2d x = xd;
  // Gauss-Newton on distort(x) = xd with a numeric Jacobian; converges in a few steps for
  // the moderate distortions real lenses have.
  for (int it = 0; it < 30; ++it) {
    const Eigen::Vector2d r = distortNormalized(D, x) - xd;
    if (r.norm() < 1e-14) break;
    Eigen::Matrix2d J;
    const double h = 1e-7;
    for (int c = 0; c < 2; ++c) {
      Eigen::Vector2d dx = Eigen::Vector2d::Zero();
      dx[c] = h;
      J.col(c) = (distortNormalized(D, x + dx) - distortNormalized(D, x - dx)) / (2 * h);
    }
    x -= J.lu().solve(r);
  }
  return x;
}

Eigen::Vector2d projectPoint(const Camera& camera, const Eigen::Vector3d& Xc) {
  const Eigen::Vector2d xn(Xc.x() / Xc.z(), Xc.y() / Xc.z());
  const Eigen::Vector2d xd = distortNormalized(camera.D, xn);
  const Eigen::Vector3d p = camera.K * Eigen::Vector3d(xd.x(), xd.y(), 1.0);
  return p.head<2>();
}

Eigen::Vector2d pixelToNormalized(const Camera& camera, const Eigen::Vector2d& pixel) {
  const Eigen::Vector3d xd = camera.K.inverse() * Eigen::Vector3d(pixel.x(), pixel.y(), 1.0);
  return undistortNormalized(camera.D, xd.head<2>() / xd.z());
}

Eigen::Vector2d undistortPixel(const Camera& camera, const Eigen::Vector2d& pixel) {
  const Eigen::Vector2d xn = pixelToNormalized(camera, pixel);
  return (camera.K * Eigen::Vector3d(xn.x(), xn.y(), 1.0)).head<2>();
}

Eigen::Matrix<double, 3, 4> projectionMatrix(const Camera& camera, const RigidTransform& pose) {
  Eigen::Matrix<double, 3, 4> Rt;
  Rt << pose.R, pose.t;
  return camera.K * Rt;
}

}  // namespace aam25d
