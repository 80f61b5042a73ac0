#pragma once
// OpenCV's distortion model and the pinhole projection as templates, so that automatic
// differentiation (Ceres Jets) and plain doubles run the same formula. common/camera.cpp's
// projectPoint and every cost function use these.
#include "common/camera.h"

namespace aam25d {

// Distorts normalised coordinates (x, y) with up to 8 coefficients k1 k2 p1 p2 k3 k4 k5 k6
// (missing ones are 0).
template <typename T>
void distortT(const Eigen::VectorXd& D, const T& x, const T& y, T* xd, T* yd) {
  auto d = [&](int i) { return T(i < D.size() ? D[i] : 0.0); };
  const T r2 = x * x + y * y;
  const T radial = (T(1) + d(0) * r2 + d(1) * r2 * r2 + d(4) * r2 * r2 * r2) /
                   (T(1) + d(5) * r2 + d(6) * r2 * r2 + d(7) * r2 * r2 * r2);
  *xd = x * radial + T(2) * d(2) * x * y + d(3) * (r2 + T(2) * x * x);
  *yd = y * radial + d(2) * (r2 + T(2) * y * y) + T(2) * d(3) * x * y;
}

// Pixel of a camera-frame point Xc; false when the point is not in front of the camera.
template <typename T>
bool projectPointT(const Camera& camera, const T* Xc, T* pixel) {
  if (!(Xc[2] > T(1e-9))) return false;
  T xd, yd;
  distortT(camera.D, Xc[0] / Xc[2], Xc[1] / Xc[2], &xd, &yd);
  const Eigen::Matrix3d& K = camera.K;
  pixel[0] = T(K(0, 0)) * xd + T(K(0, 1)) * yd + T(K(0, 2));
  pixel[1] = T(K(1, 1)) * yd + T(K(1, 2));
  return true;
}

}  // namespace aam25d
