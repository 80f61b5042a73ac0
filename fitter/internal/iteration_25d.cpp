#include "fitter/internal/iteration_25d.h"

#include <cmath>

#include "common/warp_jacobian.h"
#include "fitter/algorithms.h"
#include "fitter/fit_description.h"
#include "fitter/internal/appearance_policy.h"
#include "fitter/internal/gradient_policy.h"
#include "fitter/internal/landmark_anchors.h"
#include "fitter/internal/normal_equations.h"
#include "fitter/internal/parameter_prior.h"
#include "fitter/internal/pose.h"
#include "fitter/internal/robust_weighting.h"
#include "fitter/internal/warp_evaluation.h"

namespace aam25d {
namespace {

class Iteration25d : public FitIteration {
 public:
  Iteration25d(const FitModel& fm, const Params& params, const cv::Mat& features,
               const LandmarkAnchors& anchors)
      : fm_(fm),
        params_(params),
        features_(features),
        prior_(fm, priorWeight(fm.model(), params)),
        anchors_(anchors, prior_.scale(), fm.vertexCount()) {
    if (isRobust(params.algorithm)) weighting_ = std::make_unique<RobustWeighting>(fm, params);
    appearance_ = makeAppearancePolicy(fm, params, weighting_.get(), prior_);
    gradient_ = makeGradientPolicy(fm, params, features);
  }

  std::string evaluateWarp(const FitState& st) override {
    ev_ = evaluateWarp25d(fm_, features_, st, params_.max_outside_fraction, params_.threads);
    return ev_.failure;
  }
  std::vector<Eigen::Vector2d> warpLandmarks() const override { return ev_.vertices; }

  double formErrorImage(FitState* st, std::string* failure) override {
    *failure = appearance_->formErrorImage(ev_, st, &error_);
    return failure->empty() ? weightedRms(error_.error, error_.weights(), params_.threads) : 0.0;
  }

  // The steepest-descent images are never formed pixel by pixel: SD = B V (fitter/
  // normal_equations.h), so the shape/pose system is V^T (B^T W B) V and V^T (B^T W E).
  Increment solveIncrement(const FitState& st) override {
    const Gradient gradient = gradient_->compute(ev_, appearance_->gradientTexture(error_));
    ShapePoseSystem sys = shapePoseSystem(fm_, st.p, ev_, gradient, error_, params_.threads);
    if (prior_.active())
      ParameterPrior::add(prior_.shapePrecision(), st.p, 0, true, &sys.H, &sys.b);
    anchors_.add(ev_.vertices, sys.V, &sys.H, &sys.b);
    return appearance_->solve(sys, gradient, *gradient_, error_, st);
  }

  void update(const Increment& d, FitState* st) const override {
    st->p += d.warp.head(fm_.shapeCount());
    st->offset = foldIncrement(st->offset, d.warp.tail<6>());
    if (d.appearance.size()) st->lambda += d.appearance;
  }

  // The RMS of the error image of the current appearance (over the weights' inliers for the
  // robust algorithms).
  StateError stateError(FitState* st) override {
    StateError out;
    const WarpEvaluation ev =
        evaluateWarp25d(fm_, features_, *st, params_.max_outside_fraction, params_.threads);
    if (!ev.failure.empty()) {
      out.failure = ev.failure;
      return out;
    }
    appearance_->prepareReport(ev, st);
    const Eigen::VectorXf E = appearanceInstance(fm_, st->lambda, params_.threads) - ev.warped;
    if (weighting_) {
      const RobustWeights rw = (*weighting_)(ev, E);
      out.error = weightedRms(E, &rw.weights);
      out.visible_fraction = 1.0 - double(rw.outliers.size()) / fm_.sampleCount();
    } else {
      out.error = weightedRms(E, nullptr);
    }
    return out;
  }

  std::vector<Eigen::Vector2d> landmarksOf(const FitState& st) const override {
    const Model& model = fm_.model();
    return projectedPosedInstance(model, st.p, st.offset);
  }

  void describe(const FitState& st, FitResult* result) const override {
    describeGeometry(fm_.model(), st, result);
    result->lambda = st.lambda;
  }

 private:
  const FitModel& fm_;
  Params params_;
  cv::Mat features_;
  ParameterPrior prior_;
  AnchorTerm anchors_;
  std::unique_ptr<RobustWeighting> weighting_;
  std::unique_ptr<AppearancePolicy> appearance_;
  std::unique_ptr<GradientPolicy> gradient_;
  WarpEvaluation ev_;
  ErrorImage error_;
};

}  // namespace

ShapePoseSystem shapePoseSystem(const FitModel& fm, const Eigen::VectorXd& p,
                                const WarpEvaluation& ev, const Gradient& gradient,
                                const ErrorImage& error, int threads) {
  const VertexJacobians vj = posedVertexJacobians(fm.model(), p, ev.offset);
  ShapePoseSystem sys;
  sys.V.resize(vj.dp.rows(), fm.shapeCount() + 6);
  sys.V << vj.dp, vj.dq;
  const VertexTerms terms = vertexTerms(fm.frame(), fm.pixelRuns(), gradient.image, error.error,
                                        error.weights(), threads);
  sys.H = sys.V.transpose() * terms.BtWB * sys.V;
  sys.b = sys.V.transpose() * terms.BtWE;
  return sys;
}

void describeGeometry(const Model& model, const FitState& st, FitResult* result) {
  const FitResult d = describeFit(model, st.p, model.base_pose * st.offset);
  result->p = d.p;
  result->q = d.q;
  result->s_psi = d.s_psi;
  result->landmarks = d.landmarks;
  result->shape_camera = d.shape_camera;
  result->head_pose = d.head_pose;
}

std::unique_ptr<FitIteration> makeIteration25d(const FitModel& fm, const Params& params,
                                               const cv::Mat& features,
                                               const LandmarkAnchors& anchors) {
  return std::make_unique<Iteration25d>(fm, params, features, anchors);
}

FitResult describe25d(const FitModel& fm, const cv::Mat& features, const Eigen::VectorXd& p,
                      const RigidTransform& pose) {
  const Model& model = fm.model();
  FitState at;
  at.p = p;
  at.offset = model.base_pose.inverse() * pose;
  FitResult r = describeFit(model, at.p, pose);
  const WarpEvaluation ev = evaluateWarp25d(fm, features, at, 1.0);
  r.status = FitStatus::kConverged;
  if (!ev.failure.empty()) {
    r.status = FitStatus::kDiverged;
    r.message = ev.failure;
    return r;
  }
  const Eigen::VectorXf e = ev.warped - fm.mean();
  r.lambda = basisProject(fm.basis(), e, nullptr, 1);
  r.error = weightedRms(Eigen::VectorXf(e - fm.basis() * r.lambda.cast<float>()), nullptr);
  return r;
}

double unexplainedShare25d(const FitModel& fm, const cv::Mat& features, const Eigen::VectorXd& p,
                           const RigidTransform& pose) {
  FitState at;
  at.p = p;
  at.offset = fm.model().base_pose.inverse() * pose;
  const WarpEvaluation ev = evaluateWarp25d(fm, features, at, 1.0);
  return ev.failure.empty() ? unexplainedShare(fm, ev.warped) : INFINITY;
}

}  // namespace aam25d
