#include "builder/photo_fit.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <vector>

#include "builder/contour_residual.h"
#include "common/error.h"
#include "common/pdm.h"
#include "fitter/fitter_cache.h"

namespace aam25d {
namespace {

// One landmark through the pinhole of focal exp(log_f) centred at (cx, cy): sqrt(w) (pixel - x).
// Parameter blocks: [p (n) when n > 0], angle-axis (3), translation (3), log_f (1).
struct PhotoLandmarkResidual {
  double cx, cy;
  Eigen::Vector3d mean;
  Eigen::Matrix3Xd modes;  // the vertex's 3 rows of Phi
  Eigen::Vector2d observed;
  double sqrt_weight;
  const ContourCurve* curve;  // the vertex's, or null: a fixed point

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    const int n = static_cast<int>(modes.cols());
    const int b = n > 0 ? 1 : 0;
    const T* p = n > 0 ? params[0] : nullptr;
    T X[3];
    for (int r = 0; r < 3; ++r) {
      X[r] = T(mean[r]);
      for (int j = 0; j < n; ++j) X[r] += T(modes(r, j)) * p[j];
    }
    slideContourVertex(curve, params[b], params[b + 1], X);
    T Xc[3];
    ceres::AngleAxisRotatePoint(params[b], X, Xc);
    for (int r = 0; r < 3; ++r) Xc[r] += params[b + 1][r];
    if (!(Xc[2] > T(0))) return false;
    const T f = exp(params[b + 2][0]);
    residual[0] = T(sqrt_weight) * (f * Xc[0] / Xc[2] + T(cx) - T(observed.x()));
    residual[1] = T(sqrt_weight) * (f * Xc[1] / Xc[2] + T(cy) - T(observed.y()));
    return true;
  }
};

// The priors: sqrt(prior_weight / sigma_j^2) p_j and sqrt(prior_weight) (ln f - ln f0) / sd.
struct PriorResidual {
  Eigen::VectorXd shape_scale;  // sqrt(prior_weight) / sigma_j
  double focal_scale, log_f0;
  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    const int n = static_cast<int>(shape_scale.size());
    for (int j = 0; j < n; ++j) residual[j] = T(shape_scale[j]) * params[0][j];
    residual[n] = T(focal_scale) * (params[n > 0 ? 1 : 0][0] - T(log_f0));
    return true;
  }
};

struct Solved {
  PhotoFit fit;
  double cost = std::numeric_limits<double>::infinity();
};

Solved solveFrom(const ShapeModel& pdm, int width, int height, const Landmarks2D& landmarks,
                 const Eigen::VectorXd& weights, const PhotoFitOptions& options, double focal0,
                 double log_f_prior) {
  const int v = pdm.vertexCount(), n = pdm.modeCount();
  const Points3 mean = shapeToPoints(pdm.s0);
  const Camera start_camera = focalCamera(focal0, width, height);
  const RigidTransform start = poseFromLandmarks(start_camera, mean, landmarks, weights);
  Eigen::VectorXd p = Eigen::VectorXd::Zero(n);
  const Eigen::AngleAxisd aa(start.R);
  Eigen::Vector3d w = aa.angle() * aa.axis(), t = start.t;
  double log_f = std::log(focal0);
  std::vector<double*> blocks;
  if (n > 0) blocks.push_back(p.data());
  blocks.push_back(w.data());
  blocks.push_back(t.data());
  blocks.push_back(&log_f);
  ceres::Problem problem;
  const std::vector<const ContourCurve*> curve_of = curvesByVertex(options.fit.contour_curves, v);
  for (int i = 0; i < v; ++i) {
    if (weights[i] <= 0) continue;
    Eigen::Matrix3Xd modes(3, n);
    for (int r = 0; r < 3; ++r) modes.row(r) = pdm.phi.row(r * v + i);
    auto* cost =
        new ceres::DynamicAutoDiffCostFunction<PhotoLandmarkResidual, 8>(new PhotoLandmarkResidual{
            start_camera.K(0, 2), start_camera.K(1, 2), mean.col(i), std::move(modes),
            landmarks.points[i], std::sqrt(weights[i]), curve_of[i]});
    if (n > 0) cost->AddParameterBlock(n);
    cost->AddParameterBlock(3);
    cost->AddParameterBlock(3);
    cost->AddParameterBlock(1);
    cost->SetNumResiduals(2);
    ceres::LossFunction* loss = options.fit.robust_scale_px > 0
                                    ? new ceres::HuberLoss(options.fit.robust_scale_px)
                                    : nullptr;
    problem.AddResidualBlock(cost, loss, blocks);
  }
  if (options.fit.prior_weight > 0) {
    const double root = std::sqrt(options.fit.prior_weight);
    auto* prior = new ceres::DynamicAutoDiffCostFunction<PriorResidual, 8>(new PriorResidual{
        (root / pdm.variances.array().sqrt()).matrix(), root / options.focal_log_sd, log_f_prior});
    std::vector<double*> prior_blocks;
    if (n > 0) {
      prior->AddParameterBlock(n);
      prior_blocks.push_back(p.data());
    }
    prior->AddParameterBlock(1);
    prior_blocks.push_back(&log_f);
    prior->SetNumResiduals(n + 1);
    problem.AddResidualBlock(prior, nullptr, prior_blocks);
  }
  // Fields of view between 5 and 150 degrees: beyond them the solve has left any lens.
  const double longer = std::max(width, height);
  problem.SetParameterLowerBound(&log_f, 0, std::log(0.5 * longer / std::tan(75 * M_PI / 180)));
  problem.SetParameterUpperBound(&log_f, 0, std::log(0.5 * longer / std::tan(2.5 * M_PI / 180)));
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.fit.max_iterations;
  solver.function_tolerance = 1e-12;
  solver.gradient_tolerance = 1e-12;
  solver.parameter_tolerance = 1e-10;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  Solved s;
  s.cost = summary.final_cost;
  s.fit.camera = focalCamera(std::exp(log_f), width, height);
  const double angle = w.norm();
  s.fit.fit.pose.R = angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                               : Eigen::Matrix3d::Identity();
  s.fit.fit.pose.t = t;
  s.fit.fit.p = p;
  s.fit.fit.iterations = static_cast<int>(summary.iterations.size()) - 1;
  s.fit.fit.converged = summary.termination_type == ceres::CONVERGENCE;
  const std::vector<Eigen::Vector2d> projected =
      projectPoints(s.fit.camera, s.fit.fit.pose,
                    slidShape(options.fit.contour_curves, shapeInstance(pdm, p), s.fit.fit.pose));
  double sum2 = 0;
  int count = 0;
  for (int i = 0; i < v; ++i) {
    if (weights[i] <= 0) continue;
    sum2 += (projected[i] - landmarks.points[i]).squaredNorm();
    ++count;
  }
  s.fit.fit.rms_px = std::sqrt(sum2 / std::max(count, 1));
  if (!std::isfinite(s.fit.fit.rms_px) || !std::isfinite(s.cost)) {
    s.cost = std::numeric_limits<double>::infinity();
    s.fit.fit.converged = false;
  }
  return s;
}

}  // namespace

PhotoFit fitPdmToPhotograph(const ShapeModel& pdm, int width, int height,
                            const Landmarks2D& landmarks, const PhotoFitOptions& options) {
  const std::string& source = landmarks.source.empty() ? "landmarks" : landmarks.source;
  if (!(options.prior_fov_deg > 0 && options.prior_fov_deg < 180) ||
      !(options.focal_log_sd > 0 && std::isfinite(options.focal_log_sd)))
    throw Error(source,
                "the focal prior needs a field of view in (0, 180) degrees and a "
                "positive deviation");
  if (width <= 0 || height <= 0) throw Error(source, "the photograph has no pixels");
  // fitPdmToLandmarks' own checks of the input and its weights.
  const Eigen::VectorXd weights = checkedLandmarkWeights(pdm, landmarks, options.fit);
  const double longer = std::max(width, height);
  const double f0 = 0.5 * longer / std::tan(0.5 * options.prior_fov_deg * M_PI / 180);
  // Starts at a narrow, the prior's and a wide field of view: the focal length and the depth
  // trade off, so one start can end in the wrong valley. The prior's start initialises the pose
  // as the fixed-focal fit would: where its PnP fails, that Error (naming the file) stands.
  Solved best;
  for (const double fov : {25.0, options.prior_fov_deg, 90.0}) {
    const double focal = 0.5 * longer / std::tan(0.5 * fov * M_PI / 180);
    try {
      Solved s = solveFrom(pdm, width, height, landmarks, weights, options, focal, std::log(f0));
      if (s.cost < best.cost) best = std::move(s);
    } catch (const Error&) {
      if (fov == options.prior_fov_deg) throw;  // the others may fail where this one does not
    }
  }
  if (std::isfinite(best.cost)) return best.fit;
  // No start converged to a finite cost: the fixed-focal fit through the prior's camera.
  const Camera prior_camera = focalCamera(f0, width, height);
  return {fitPdmToLandmarks(pdm, prior_camera, landmarks, options.fit), prior_camera};
}

Points3 liftedPhotographShape(const ShapeModel& pdm, const PhotoFit& fit,
                              const Landmarks2D& landmarks,
                              const std::vector<ContourCurve>& curves) {
  const Points3 instance = slidShape(curves, shapeInstance(pdm, fit.fit.p), fit.fit.pose);
  const Eigen::Matrix3d& K = fit.camera.K;
  Points3 lifted(3, instance.cols());
  for (Eigen::Index i = 0; i < instance.cols(); ++i) {
    const double depth = fit.fit.pose.apply(instance.col(i)).z();
    const Eigen::Vector2d& x = landmarks.points[i];
    lifted.col(i) << depth * (x.x() - K(0, 2)) / K(0, 0), depth * (x.y() - K(1, 2)) / K(1, 1),
        depth;
  }
  // A contour landmark marks the silhouette of this pose: slid back by its shift, it is the
  // point the PDM's convention (the base pose's silhouette) stores.
  const Points3 fixed = shapeInstance(pdm, fit.fit.p);
  for (const ContourCurve& c : curves)
    lifted.col(c.vertex) -= fit.fit.pose.R * (instance.col(c.vertex) - fixed.col(c.vertex));
  return lifted;
}

std::optional<std::string> implausiblePhotoFit(const ShapeModel& pdm, const PhotoFit& fit,
                                               const Landmarks2D& landmarks,
                                               const PhotoFitOptions& options) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = -lo;
  for (const Eigen::Vector2d& x : landmarks.points) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  const double extent = (hi - lo).norm();
  char text[160];
  if (!(extent > 0)) return std::string("the landmarks coincide");
  if (!(fit.fit.rms_px <= options.max_rms_share * extent)) {
    std::snprintf(text, sizeof text,
                  "the PDM meets its landmarks only to %.1f px RMS (%.1f %% of their extent; at "
                  "most %.1f %%)",
                  fit.fit.rms_px, 100 * fit.fit.rms_px / extent, 100 * options.max_rms_share);
    return std::string(text);
  }
  const double sigmas = fit.fit.p.cwiseQuotient(pdm.variances.cwiseSqrt()).norm();
  if (!(sigmas <= options.max_shape_sigmas)) {
    std::snprintf(text, sizeof text,
                  "its shape lies %.1f standard deviations from the PDM's mean (at most %.1f)",
                  sigmas, options.max_shape_sigmas);
    return std::string(text);
  }
  return std::nullopt;
}

}  // namespace aam25d
