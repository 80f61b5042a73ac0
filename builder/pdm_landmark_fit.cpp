#include "builder/pdm_landmark_fit.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <string>
#include <vector>

#include "builder/contour_residual.h"
#include "common/contour_slide.h"
#include "common/error.h"
#include "common/pdm.h"
#include "common/projection.h"

namespace aam25d {

namespace {

// Residual of one landmark: sqrt(w) (project(R(w) (s0_i + Phi_i p) + t) - x_i). Parameter
// blocks: [p (n) when n > 0], angle-axis (3), translation (3).
struct LandmarkResidual {
  LandmarkResidual(const Camera& camera, Eigen::Vector3d mean, Eigen::Matrix3Xd modes,
                   Eigen::Vector2d observed, double sqrt_weight, const ContourCurve* curve)
      : camera(camera),
        mean(std::move(mean)),
        modes(std::move(modes)),
        observed(std::move(observed)),
        sqrt_weight(sqrt_weight),
        curve(curve) {}

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    const int n = static_cast<int>(modes.cols());
    const T* p = n > 0 ? params[0] : nullptr;
    const T* w = params[n > 0 ? 1 : 0];
    const T* t = params[n > 0 ? 2 : 1];
    T X[3];
    for (int r = 0; r < 3; ++r) {
      X[r] = T(mean[r]);
      for (int j = 0; j < n; ++j) X[r] += T(modes(r, j)) * p[j];
    }
    slideContourVertex(curve, w, t, X);
    T Xc[3];
    ceres::AngleAxisRotatePoint(w, X, Xc);
    for (int r = 0; r < 3; ++r) Xc[r] += t[r];
    T pixel[2];
    if (!projectPointT(camera, Xc, pixel)) return false;
    residual[0] = T(sqrt_weight) * (pixel[0] - T(observed.x()));
    residual[1] = T(sqrt_weight) * (pixel[1] - T(observed.y()));
    return true;
  }

  const Camera& camera;
  Eigen::Vector3d mean;
  Eigen::Matrix3Xd modes;  // the vertex's 3 rows of Phi
  Eigen::Vector2d observed;
  double sqrt_weight;
  const ContourCurve* curve;  // the vertex's, or null: a fixed point
};

// Gaussian shape prior as residuals sqrt(prior_weight / sigma_j^2) p_j (linear, so analytic).
class ShapePrior : public ceres::CostFunction {
 public:
  explicit ShapePrior(Eigen::VectorXd scale) : scale_(std::move(scale)) {
    set_num_residuals(static_cast<int>(scale_.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(scale_.size()));
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const final {
    const Eigen::Index n = scale_.size();
    for (Eigen::Index j = 0; j < n; ++j) residuals[j] = scale_[j] * params[0][j];
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(
          jacobians[0], n, n);
      J = scale_.asDiagonal();
    }
    return true;
  }

 private:
  Eigen::VectorXd scale_;
};

// Mean squared reprojection distance of the PDM-frame points over the landmarks with w_i > 0.
double meanSquaredError(const Camera& camera, const RigidTransform& pose, const Points3& points,
                        const Landmarks2D& landmarks, const Eigen::VectorXd& weights) {
  double sum2 = 0;
  int count = 0;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (weights[i] <= 0) continue;
    const Eigen::Vector3d Xc = pose.apply(points.col(i));
    if (Xc.z() <= 0) return std::numeric_limits<double>::infinity();
    sum2 += (projectPoint(camera, Xc) - landmarks.points[i]).squaredNorm();
    ++count;
  }
  return sum2 / std::max(count, 1);
}

RigidTransform fromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  RigidTransform pose;
  cv::cv2eigen(R, pose.R);
  for (int r = 0; r < 3; ++r) pose.t[r] = tvec.at<double>(r);
  return pose;
}

}  // namespace

RigidTransform poseFromLandmarks(const Camera& camera, const Points3& mean,
                                 const Landmarks2D& landmarks, const Eigen::VectorXd& weights) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (Eigen::Index i = 0; i < mean.cols(); ++i) {
    if (weights[i] <= 0) continue;
    object.emplace_back(mean(0, i), mean(1, i), mean(2, i));
    image.emplace_back(landmarks.points[i].x(), landmarks.points[i].y());
  }
  if (object.size() < 6)
    throw Error(landmarks.source, "only " + std::to_string(object.size()) +
                                      " landmarks with positive weight; the pose needs 6");
  cv::Mat K, D;
  cv::eigen2cv(camera.K, K);
  if (camera.D.size() > 0) {
    cv::eigen2cv(camera.D, D);
  }
  std::vector<RigidTransform> candidates;
  try {
    cv::Mat rvec, tvec;
    if (cv::solvePnP(object, image, K, D, rvec, tvec, false, cv::SOLVEPNP_EPNP)) {
      cv::solvePnP(object, image, K, D, rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
      candidates.push_back(fromRvecTvec(rvec, tvec));
    }
  } catch (const cv::Exception&) {
    // A degenerate configuration for EPnP; SQPnP below may still succeed.
  }
  try {
    cv::Mat rvec, tvec;
    if (cv::solvePnP(object, image, K, D, rvec, tvec, false, cv::SOLVEPNP_SQPNP))
      candidates.push_back(fromRvecTvec(rvec, tvec));
  } catch (const cv::Exception&) {
  }
  double best = std::numeric_limits<double>::infinity();
  RigidTransform pose;
  for (const RigidTransform& c : candidates) {
    const double e = meanSquaredError(camera, c, mean, landmarks, weights);
    if (e < best) {
      best = e;
      pose = c;
    }
  }
  if (!std::isfinite(best))
    throw Error(landmarks.source,
                "could not initialise the pose (PnP failed or put the face "
                "behind the camera)");
  return pose;
}

Eigen::VectorXd checkedLandmarkWeights(const ShapeModel& pdm, const Landmarks2D& landmarks,
                                       const PdmFitOptions& options) {
  const int v = pdm.vertexCount();
  const int n = pdm.modeCount();
  const std::string& source = landmarks.source.empty() ? "landmarks" : landmarks.source;
  if (static_cast<int>(landmarks.size()) != v)
    throw Error(source, std::to_string(landmarks.size()) + " landmarks but the PDM has " +
                            std::to_string(v) + " vertices");
  if (pdm.phi.rows() != 3 * v || pdm.variances.size() != n)
    throw Error(source, "malformed PDM: phi is " + std::to_string(pdm.phi.rows()) + "x" +
                            std::to_string(n) + ", " + std::to_string(pdm.variances.size()) +
                            " variances, for " + std::to_string(v) + " vertices");
  Eigen::VectorXd weights = Eigen::VectorXd::Ones(v);
  if (options.landmark_weights.size() > 0) {
    if (options.landmark_weights.size() != v)
      throw Error(source, std::to_string(options.landmark_weights.size()) +
                              " landmark weights for " + std::to_string(v) + " landmarks");
    if (!options.landmark_weights.allFinite() || options.landmark_weights.minCoeff() < 0)
      throw Error(source, "landmark weights must be finite and >= 0");
    weights = options.landmark_weights;
  }
  for (const Eigen::Vector2d& x : landmarks.points)
    if (!x.allFinite()) throw Error(source, "non-finite landmark");
  if (options.prior_weight < 0 || !std::isfinite(options.prior_weight))
    throw Error(source, "prior_weight must be finite and >= 0");
  if (options.prior_weight > 0 && n > 0 && !(pdm.variances.minCoeff() > 0))
    throw Error(source, "the shape prior needs positive mode variances");
  return weights;
}

PdmFit fitPdmToLandmarks(const ShapeModel& pdm, const Camera& camera, const Landmarks2D& landmarks,
                         const PdmFitOptions& options) {
  const int v = pdm.vertexCount();
  const int n = pdm.modeCount();
  const Eigen::VectorXd weights = checkedLandmarkWeights(pdm, landmarks, options);

  const Points3 mean = shapeToPoints(pdm.s0);
  const RigidTransform start = poseFromLandmarks(camera, mean, landmarks, weights);

  PdmFit fit;
  fit.p = Eigen::VectorXd::Zero(n);
  Eigen::Vector3d w = Eigen::AngleAxisd(start.R).angle() * Eigen::AngleAxisd(start.R).axis();
  Eigen::Vector3d t = start.t;

  ceres::Problem problem;
  std::vector<double*> blocks;
  if (n > 0) blocks.push_back(fit.p.data());
  blocks.push_back(w.data());
  blocks.push_back(t.data());
  const std::vector<const ContourCurve*> curve_of = curvesByVertex(options.contour_curves, v);
  for (int i = 0; i < v; ++i) {
    if (weights[i] <= 0) continue;
    Eigen::Matrix3Xd modes(3, n);
    for (int r = 0; r < 3; ++r) modes.row(r) = pdm.phi.row(r * v + i);
    auto* cost = new ceres::DynamicAutoDiffCostFunction<LandmarkResidual, 8>(
        new LandmarkResidual(camera, mean.col(i), std::move(modes), landmarks.points[i],
                             std::sqrt(weights[i]), curve_of[i]));
    if (n > 0) cost->AddParameterBlock(n);
    cost->AddParameterBlock(3);
    cost->AddParameterBlock(3);
    cost->SetNumResiduals(2);
    ceres::LossFunction* loss =
        options.robust_scale_px > 0 ? new ceres::HuberLoss(options.robust_scale_px) : nullptr;
    problem.AddResidualBlock(cost, loss, blocks);
  }
  if (n > 0 && options.prior_weight > 0)
    problem.AddResidualBlock(
        new ShapePrior((options.prior_weight / pdm.variances.array()).sqrt().matrix()), nullptr,
        fit.p.data());

  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  // Tight tolerances: the fit is ground truth for later experiments.
  solver.function_tolerance = 1e-14;
  solver.gradient_tolerance = 1e-14;
  solver.parameter_tolerance = 1e-12;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);

  const double angle = w.norm();
  fit.pose.R = angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                         : Eigen::Matrix3d::Identity();
  fit.pose.t = t;
  fit.iterations = static_cast<int>(summary.iterations.size()) - 1;  // entry 0 is the start
  fit.converged = summary.termination_type == ceres::CONVERGENCE;
  fit.rms_px = std::sqrt(meanSquaredError(
      camera, fit.pose, slidShape(options.contour_curves, shapeInstance(pdm, fit.p), fit.pose),
      landmarks, weights));
  if (!std::isfinite(fit.rms_px)) fit.converged = false;
  return fit;
}

}  // namespace aam25d
