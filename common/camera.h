#pragma once
// A calibrated pinhole camera with OpenCV's distortion model (k1 k2 p1 p2 [k3 [k4 k5 k6]]).
// Points are in the camera frame, OpenCV axes (x right, y down, z forward), millimetres.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace aam25d {

struct Camera {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  // fx, skew, cx / 0, fy, cy / 0, 0, 1
  Eigen::VectorXd D = Eigen::VectorXd::Zero(5);     // OpenCV order; 4, 5 or 8 coefficients
  int width = 0;
  int height = 0;

  bool hasDistortion() const { return D.size() > 0 && D.cwiseAbs().maxCoeff() > 0.0; }
};

// Rigid transform x_cam = R * X + t.
struct RigidTransform {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d apply(const Eigen::Vector3d& X) const { return R * X + t; }
  RigidTransform inverse() const { return {R.transpose(), -R.transpose() * t}; }
  bool isIdentity() const {
    return R == Eigen::Matrix3d::Identity() && t == Eigen::Vector3d::Zero();
  }
  // (this * other)(X) = this(other(X))
  RigidTransform operator*(const RigidTransform& other) const {
    return {R * other.R, R * other.t + t};
  }
};

// [a]x, the matrix of the cross product a x (.): the first-order rotation increment's
// derivative, R (I + [w]x) X = R X - R [X]x w.
Eigen::Matrix3d crossMatrix(const Eigen::Vector3d& a);

// Applies the distortion model to normalised coordinates (x/z, y/z).
Eigen::Vector2d distortNormalized(const Eigen::VectorXd& D, const Eigen::Vector2d& xn);

// Inverts distortNormalized by fixed-point iteration refined with Gauss-Newton.
Eigen::Vector2d undistortNormalized(const Eigen::VectorXd& D, const Eigen::Vector2d& xd);

// Pixel of a camera-frame point (z > 0 expected), distortion included.
Eigen::Vector2d projectPoint(const Camera& camera, const Eigen::Vector3d& Xc);

// Normalised, undistorted coordinates of a pixel (the ray direction is (x, y, 1)).
Eigen::Vector2d pixelToNormalized(const Camera& camera, const Eigen::Vector2d& pixel);

// Pixel -> undistorted pixel (the pinhole pixel the same ray would hit without distortion).
Eigen::Vector2d undistortPixel(const Camera& camera, const Eigen::Vector2d& pixel);

// What makes `camera` unusable, or "" when nothing does: K not a finite upper-triangular
// intrinsic matrix with fx, fy > 0; an image size outside 1..100000; a distortion model the
// projection does not read (it reads 0, 4, 5 or 8 coefficients). The model file's reader and
// writer and withCamera (fitter/camera_rescale.h) check cameras with it.
std::string cameraProblem(const Camera& camera);

}  // namespace aam25d
