#include "calib/triangulation.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <cmath>

#include "common/error.h"
#include "common/projection.h"

namespace aam25d {

namespace {

// Reprojection residual of a 3D point (camera-1 frame) in one calibrated camera, distortion
// included; the camera is fixed, only the point moves.
struct PointReprojection {
  PointReprojection(const Camera& camera, const RigidTransform& pose, const Eigen::Vector2d& obs)
      : camera_(camera), pose_(pose), observed_(obs) {}

  template <typename T>
  bool operator()(const T* const X, T* residual) const {
    T Xc[3];
    for (int r = 0; r < 3; ++r)
      Xc[r] = T(pose_.R(r, 0)) * X[0] + T(pose_.R(r, 1)) * X[1] + T(pose_.R(r, 2)) * X[2] +
              T(pose_.t[r]);
    T pixel[2];
    if (!projectPointT(camera_, Xc, pixel)) return false;
    residual[0] = pixel[0] - T(observed_.x());
    residual[1] = pixel[1] - T(observed_.y());
    return true;
  }

  const Camera& camera_;
  const RigidTransform& pose_;
  Eigen::Vector2d observed_;
};

int countViews(const std::vector<std::optional<Eigen::Vector2d>>& observations) {
  int n = 0;
  for (const auto& o : observations) n += o.has_value();
  return n;
}

}  // namespace

double reprojectionError(const Rig& rig, int camera, const Eigen::Vector3d& X,
                         const Eigen::Vector2d& observed) {
  const Eigen::Vector3d Xc = rig.poses[camera].apply(X);
  if (Xc.z() <= 0) return std::numeric_limits<double>::infinity();
  return (projectPoint(rig.cameras[camera], Xc) - observed).norm();
}

Eigen::Vector3d triangulateLinear(const Rig& rig,
                                  const std::vector<std::optional<Eigen::Vector2d>>& observations) {
  if (observations.size() != rig.size())
    throw Error("triangulation: " + std::to_string(observations.size()) +
                " observation slots for a rig of " + std::to_string(rig.size()) + " cameras");
  if (countViews(observations) < 2) throw Error("triangulation needs at least two views");
  // DLT on normalised, undistorted coordinates: x ~ [R|t] X, two equations per view.
  Eigen::MatrixXd A(2 * countViews(observations), 4);
  int row = 0;
  for (size_t c = 0; c < observations.size(); ++c) {
    if (!observations[c]) continue;
    const Eigen::Vector2d xn = pixelToNormalized(rig.cameras[c], *observations[c]);
    Eigen::Matrix<double, 3, 4> P;
    P << rig.poses[c].R, rig.poses[c].t;
    A.row(row++) = xn.x() * P.row(2) - P.row(0);
    A.row(row++) = xn.y() * P.row(2) - P.row(1);
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  return h.head<3>() / h[3];
}

TriangulatedPoint triangulatePoint(const Rig& rig,
                                   const std::vector<std::optional<Eigen::Vector2d>>& observations,
                                   const TriangulationOptions& options) {
  TriangulatedPoint result;
  result.X = triangulateLinear(rig, observations);
  ceres::Problem problem;
  for (size_t c = 0; c < observations.size(); ++c) {
    if (!observations[c]) continue;
    auto* cost = new ceres::AutoDiffCostFunction<PointReprojection, 2, 3>(
        new PointReprojection(rig.cameras[c], rig.poses[c], *observations[c]));
    ceres::LossFunction* loss = options.robust_scale_px > 0 && countViews(observations) >= 3
                                    ? new ceres::CauchyLoss(options.robust_scale_px)
                                    : nullptr;
    problem.AddResidualBlock(cost, loss, result.X.data());
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);

  double sum2 = 0;
  result.view_errors_px.assign(observations.size(), std::numeric_limits<double>::quiet_NaN());
  for (size_t c = 0; c < observations.size(); ++c) {
    if (!observations[c]) continue;
    const double e = reprojectionError(rig, static_cast<int>(c), result.X, *observations[c]);
    result.view_errors_px[c] = e;
    sum2 += e * e;
    ++result.views;
  }
  result.rms_px = std::sqrt(sum2 / result.views);
  return result;
}

}  // namespace aam25d
