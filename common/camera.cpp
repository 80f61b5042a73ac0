#include "common/camera.h"

#include <Eigen/Dense>

#include "common/projection.h"

namespace aam25d {

Eigen::Vector2d distortNormalized(const Eigen::VectorXd& D, const Eigen::Vector2d& xn) {
  double d[kDistortionCoefficients];
  distortionCoefficientsT(D, d);
  Eigen::Vector2d out;
  distortNormalizedT(d, xn.x(), xn.y(), &out.x(), &out.y());
  return out;
}

Eigen::Matrix3d crossMatrix(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return m;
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
  // Points behind the camera still get the formula's value, as callers check depth themselves.
  double intrinsics[5], d[kDistortionCoefficients];
  cameraParametersT(camera, intrinsics, d);
  Eigen::Vector2d pixel;
  imgFromCamT(intrinsics, d, Xc.data(), pixel.data());
  return pixel;
}

Eigen::Vector2d pixelToNormalized(const Camera& camera, const Eigen::Vector2d& pixel) {
  return undistortNormalized(camera.D, distortedFromPixel(camera.K, pixel));
}

Eigen::Vector2d undistortPixel(const Camera& camera, const Eigen::Vector2d& pixel) {
  const Eigen::Vector2d xn = pixelToNormalized(camera, pixel);
  return (camera.K * Eigen::Vector3d(xn.x(), xn.y(), 1.0)).head<2>();
}

std::string cameraProblem(const Camera& c) {
  if (!c.K.allFinite() || c.K(0, 0) <= 0 || c.K(1, 1) <= 0 || c.K(2, 2) != 1.0 || c.K(1, 0) != 0 ||
      c.K(2, 0) != 0 || c.K(2, 1) != 0)
    return "camera matrix K is not a valid upper-triangular intrinsic matrix";
  if (c.width <= 0 || c.height <= 0 || c.width > 100000 || c.height > 100000)
    return "camera image size is invalid";
  // The camera model (common/projection.h) reads k1 k2 p1 p2 k3 k4 k5 k6. OpenCV's 12 and 14
  // coefficient forms add thin-prism and tilted-sensor terms it would silently drop.
  if (!(c.D.size() == 0 || c.D.size() == 4 || c.D.size() == 5 || c.D.size() == 8))
    return "camera distortion has " + std::to_string(c.D.size()) +
           " coefficients; aam25d reads 0, 4, 5 or 8 (k1 k2 p1 p2 [k3 [k4 k5 k6]]), not "
           "OpenCV's thin-prism (12) or tilted-sensor (14) models";
  return "";
}

}  // namespace aam25d
