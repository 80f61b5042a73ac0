#pragma once
// The one camera model: OpenCV's pinhole (fx, fy, cx, cy and skew) with its distortion of up to
// 8 coefficients k1 k2 p1 p2 k3 k4 k5 k6 (radial, tangential, rational). Each formula is a
// template over the scalar (double, or a ceres::Jet for automatic differentiation) that reads
// plain coefficient arrays, so a Camera and a Ceres parameter block project alike. Every caller
// projects through it:
//   projectPoint / pixelToNormalized (common/camera.cpp), and through them the renderer, the
//   builder and the fitter's warp (common/warp_jacobian.cpp, whose analytic Jacobian
//   projectionJacobian is tested against projectPoint);
//   the Ceres costs of the rig calibration (calib/rig_calibration.cpp), the triangulation
//   (calib/triangulation.cpp), the builder's monocular PDM fit (builder/pdm_landmark_fit.cpp)
//   and its multi-view bundle adjustment (builder/multiview_reconstruction.cpp).
// Another camera model would be another pair of functions here (distortion and its inverse),
// its Jacobian beside projectionJacobian, and its coefficients in the file formats.
#include "common/camera.h"

namespace aam25d {

// The most distortion coefficients the model reads; Camera::D may hold 0, 4, 5 or 8.
inline constexpr int kDistortionCoefficients = 8;

// Distorts normalised coordinates (x, y) with `d` = k1 k2 p1 p2 k3 k4 k5 k6 (all 8 given;
// unused ones 0: the rational denominator is then exactly 1).
template <typename T>
void distortNormalizedT(const T* d, const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial = (T(1) + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2) /
                   (T(1) + d[5] * r2 + d[6] * r2 * r2 + d[7] * r2 * r2 * r2);
  *xd = x * radial + T(2) * d[2] * x * y + d[3] * (r2 + T(2) * x * x);
  *yd = y * radial + d[2] * (r2 + T(2) * y * y) + T(2) * d[3] * x * y;
}

// Pixel of distorted normalised coordinates: the upper two rows of K.
template <typename T>
void pixelFromDistortedT(const T& fx, const T& fy, const T& cx, const T& cy, const T& skew,
                         const T& xd, const T& yd, T* pixel) {
  pixel[0] = fx * xd + skew * yd + cx;
  pixel[1] = fy * yd + cy;
}

// Pixel of a camera-frame point Xc with intrinsics (fx, fy, cx, cy, skew) and the 8
// coefficients `d`. Does not check the depth (see projectPointT).
template <typename T>
void imgFromCamT(const T* intrinsics, const T* d, const T* Xc, T* pixel) {
  T xd, yd;
  distortNormalizedT(d, Xc[0] / Xc[2], Xc[1] / Xc[2], &xd, &yd);
  pixelFromDistortedT(intrinsics[0], intrinsics[1], intrinsics[2], intrinsics[3], intrinsics[4], xd,
                      yd, pixel);
}

// The 8 coefficients of `D` (0, 4, 5 or 8 of them) as T, the missing ones 0.
template <typename T>
void distortionCoefficientsT(const Eigen::VectorXd& D, T* d) {
  for (int i = 0; i < kDistortionCoefficients; ++i) d[i] = T(i < D.size() ? D[i] : 0.0);
}

// A Camera's intrinsics (fx, fy, cx, cy, skew) and its 8 distortion coefficients as T.
template <typename T>
void cameraParametersT(const Camera& camera, T* intrinsics, T* d) {
  const Eigen::Matrix3d& K = camera.K;
  intrinsics[0] = T(K(0, 0));
  intrinsics[1] = T(K(1, 1));
  intrinsics[2] = T(K(0, 2));
  intrinsics[3] = T(K(1, 2));
  intrinsics[4] = T(K(0, 1));
  distortionCoefficientsT(camera.D, d);
}

// Pixel of a camera-frame point Xc; false when the point is not in front of the camera.
template <typename T>
bool projectPointT(const Camera& camera, const T* Xc, T* pixel) {
  if (!(Xc[2] > T(1e-9))) return false;
  T intrinsics[5], d[kDistortionCoefficients];
  cameraParametersT(camera, intrinsics, d);
  imgFromCamT(intrinsics, d, Xc, pixel);
  return true;
}

// The distorted normalised coordinates of a pixel: the inverse of pixelFromDistortedT.
inline Eigen::Vector2d distortedFromPixel(const Eigen::Matrix3d& K, const Eigen::Vector2d& p) {
  const double yd = (p.y() - K(1, 2)) / K(1, 1);
  return {(p.x() - K(0, 2) - K(0, 1) * yd) / K(0, 0), yd};
}

}  // namespace aam25d
