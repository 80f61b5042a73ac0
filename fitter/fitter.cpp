#include "fitter/fitter.h"

#include <cmath>

#include "common/error.h"
#include "common/warp.h"
#include "common/warp_jacobian.h"
#include "fitter/fit_driver.h"
#include "fitter/fit_model.h"
#include "fitter/gradient_policy.h"
#include "fitter/inverse_compositional.h"
#include "fitter/iteration_25d.h"
#include "fitter/parameter_prior.h"
#include "fitter/pose.h"

namespace aam25d {
namespace {

void requireCameraSize(const Model& model, const cv::Mat& image) {
  if (image.cols != model.camera.width || image.rows != model.camera.height)
    throw Error("the image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                " but the model's camera is " + std::to_string(model.camera.width) + "x" +
                std::to_string(model.camera.height));
}

// The state a fit starts from: the mean shape and appearance where `start` gives none, the pose
// offset T_AAM = T0^-1 T_init (eq. 47) or the 2D similarity.
FitState initialState(const FitModel& fm, const InitialEstimate& start) {
  const int n = fm.shapeCount(), M = fm.appearanceCount();
  FitState st;
  st.p = start.p.size() ? start.p : Eigen::VectorXd::Zero(n);
  st.lambda = start.lambda.size() ? start.lambda : Eigen::VectorXd::Zero(M);
  if (st.p.size() != n || st.lambda.size() != M)
    throw Error("the initial estimate has " + std::to_string(st.p.size()) + " shape and " +
                std::to_string(st.lambda.size()) + " appearance parameters; the model has " +
                std::to_string(n) + " and " + std::to_string(M));
  st.offset = fm.model().base_pose.inverse() * start.pose;
  st.similarity = start.similarity;
  return st;
}

}  // namespace

std::string fitStatusName(FitStatus s) {
  switch (s) {
    case FitStatus::kConverged:
      return "converged";
    case FitStatus::kIterationLimit:
      return "iteration_limit";
    case FitStatus::kDiverged:
      return "diverged";
    case FitStatus::kNoFace:
      return "no_face";
  }
  return "unknown";
}

double pointRms(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  if (a.size() != b.size() || a.empty()) throw Error("pointRms: landmark counts differ");
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]).squaredNorm();
  return std::sqrt(sum / a.size());
}

FitResult describeFit(const Model& model, const Eigen::VectorXd& p, const RigidTransform& pose) {
  FitResult r;
  const RigidTransform offset = model.base_pose.inverse() * pose;
  r.p = p.size() ? p : Eigen::VectorXd::Zero(model.pdm.modeCount());
  r.q = poseVector(offset);
  r.s_psi = poseOffsetShape(model.pdm.s0, offset);
  r.landmarks = projectedInstance(model, r.p, {}, r.s_psi);
  const Eigen::VectorXd s = pdmInstance(model.pdm, r.p, {}, r.s_psi);
  const int v = model.pdm.vertexCount();
  r.shape_camera.resize(3, v);
  for (int k = 0; k < v; ++k)
    r.shape_camera.col(k) = model.base_pose.apply(Eigen::Vector3d(s[k], s[v + k], s[2 * v + k]));
  r.head_pose = headPoseOf(pose);
  return r;
}

Fitter::Fitter(Model model, Params params)
    : Fitter(std::make_shared<const FitModel>(std::move(model)), params) {}

Fitter::Fitter(std::shared_ptr<const FitModel> fit_model, Params params)
    : fit_model_(std::move(fit_model)), params_(params) {
  if (!fit_model_) throw Error("Fitter: no model");
  if (params_.max_iterations < 1 || params_.max_iterations > 10000)
    throw Error("Fitter: max_iterations must be in 1..10000");
  if (!(params_.epsilon >= 0)) throw Error("Fitter: epsilon must be >= 0");
  if (!(params_.outlier_fraction >= 0 && params_.outlier_fraction < 1))
    throw Error("Fitter: the outlier fraction must be in [0, 1)");
  if (params_.prior_weight && !isValidPriorWeight(*params_.prior_weight))
    throw Error("Fitter: the prior weight must be finite and not negative");
  if (isRobust(params_.algorithm) && params_.robust_scale == RobustScale::kModelMad &&
      fit_model_->madScale().size() == 0)
    throw Error(
        "the model holds no robust scale estimates (MAD of training fits); rebuild it "
        "with this version of aam25d-build, or use --robust-scale fraction:0.1");
  const bool model_2d = fit_model_->model().is2d();
  if (model_2d != is2dAlgorithm(params_.algorithm))
    throw Error(model_2d ? "this is a 2D AAM: fit it with " +
                               algorithmNames(AlgorithmFamily::kInverseCompositional2d) + ", not " +
                               algorithmName(params_.algorithm)
                         : "this is a 2.5D model: " + algorithmName(params_.algorithm) +
                               " fits 2D AAMs (aam25d-build --2d) only");
}

FitResult Fitter::describe(const cv::Mat& image, const InitialEstimate& at) const {
  const FitModel& fm = *fit_model_;
  if (fm.model().is2d()) return describe2d(fm, image, at);
  requireCameraSize(fm.model(), image);
  const Eigen::VectorXd p = at.p.size() ? at.p : Eigen::VectorXd::Zero(fm.shapeCount());
  if (p.size() != fm.shapeCount()) throw Error("describe: wrong number of shape parameters");
  return describe25d(fm, toGreyFloat(image), p, at.pose);
}

void Fitter::precompute() const {
  const FitModel& fm = *fit_model_;
  if (is2dAlgorithm(params_.algorithm))
    precompute2d(fm, params_);
  else
    precomputeGradientCoupling(fm, params_);
}

const Model& Fitter::model() const { return fit_model_->model(); }

FitResult Fitter::fit(const cv::Mat& image, const InitialEstimate& start) const {
  const FitModel& fm = *fit_model_;
  const Model& model = fm.model();
  if (!model.is2d()) requireCameraSize(model, image);
  const FitState st = initialState(fm, start);
  const cv::Mat grey = toGreyFloat(image);
  // The constructor checked that the algorithm's family matches the model.
  const std::unique_ptr<FitIteration> iteration =
      algorithmInfo(params_.algorithm).family == AlgorithmFamily::kInverseCompositional2d
          ? makeIteration2d(fm, params_, grey)
          : makeIteration25d(fm, params_, grey);
  return runFit(*iteration, st, params_);
}

}  // namespace aam25d
