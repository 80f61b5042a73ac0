#include "fitter/multiview_fitter.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <vector>

#include "common/error.h"
#include "common/warp.h"
#include "common/warp_jacobian.h"
#include "fitter/algorithms.h"
#include "fitter/camera_rescale.h"
#include "fitter/fitter.h"
#include "fitter/internal/appearance_policy.h"
#include "fitter/internal/fit_driver.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/fitter_internals.h"
#include "fitter/internal/gradient_policy.h"
#include "fitter/internal/iteration_25d.h"
#include "fitter/internal/normal_equations.h"
#include "fitter/internal/parallel.h"
#include "fitter/internal/parameter_prior.h"
#include "fitter/internal/pose.h"
#include "fitter/internal/robust_weighting.h"
#include "fitter/internal/warp_evaluation.h"

namespace aam25d {
namespace {

// One view's share of an iteration: its model, feature image and policies, and what the
// iteration's steps leave for the next.
struct View {
  View(const FitModel& fm, const cv::Mat& features, const Params& params,
       const ParameterPrior& prior)
      : fm(fm), features(features) {
    if (isRobust(params.algorithm)) weighting = std::make_unique<RobustWeighting>(fm, params);
    appearance = makeAppearancePolicy(fm, params, weighting.get(), prior);
    gradient = makeGradientPolicy(fm, params, features);
  }
  const FitModel& fm;
  cv::Mat features;
  std::unique_ptr<RobustWeighting> weighting;
  std::unique_ptr<AppearancePolicy> appearance;
  std::unique_ptr<GradientPolicy> gradient;
  WarpEvaluation ev;
  ErrorImage error;
};

// The fit state holds the shared p and pose offset and every view's lambda, one after the
// other; a view sees p, the offset and its own lambda.
class MultiViewIteration : public FitIteration {
 public:
  // `reference`: camera 1's model, whose frame the result is described in (its view may have no
  // image and so not be among `fms`).
  MultiViewIteration(const Model& reference, const std::vector<const FitModel*>& fms,
                     const std::vector<cv::Mat>& features, const Params& params)
      : reference_(reference),
        params_(params),
        prior_(*fms[0], priorWeight(fms[0]->model(), params)),
        M_(fms[0]->appearanceCount()) {
    for (size_t k = 0; k < fms.size(); ++k)
      views_.push_back(std::make_unique<View>(*fms[k], features[k], params, prior_));
  }

  std::string evaluateWarp(const FitState& st) override {
    evaluated_ = st;
    forEachView([&](size_t k) {
      View& v = *views_[k];
      v.ev = evaluateWarp25d(v.fm, v.features, viewState(st, k), params_.max_outside_fraction,
                             params_.threads);
    });
    for (size_t k = 0; k < views_.size(); ++k)
      if (!views_[k]->ev.failure.empty()) return viewName(k) + views_[k]->ev.failure;
    return "";
  }
  // Camera 1's, whether or not its view has an image.
  std::vector<Eigen::Vector2d> warpLandmarks() const override { return landmarksOf(evaluated_); }

  // The cost: the RMS over every view's samples (each view has as many).
  double formErrorImage(FitState* st, std::string* failure) override {
    std::vector<std::string> failures(views_.size());
    std::vector<FitState> states(views_.size());
    std::vector<double> rms(views_.size(), 0.0);
    forEachView([&](size_t k) {
      View& v = *views_[k];
      states[k] = viewState(*st, k);
      failures[k] = v.appearance->formErrorImage(v.ev, &states[k], &v.error);
      if (failures[k].empty()) rms[k] = weightedRms(v.error.error, v.error.weights());
    });
    double sum = 0;
    for (size_t k = 0; k < views_.size(); ++k) {
      if (!failures[k].empty()) {
        *failure = viewName(k) + failures[k];
        return 0;
      }
      st->lambda.segment(k * M_, M_) = states[k].lambda;
      sum += rms[k] * rms[k];
    }
    return std::sqrt(sum / views_.size());
  }

  Increment solveIncrement(const FitState& st) override {
    const int P = static_cast<int>(st.p.size()) + 6;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(P, P);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(P);
    std::vector<ReducedSystem> reduced(views_.size());
    forEachView([&](size_t k) {
      View& v = *views_[k];
      const FitState s = viewState(st, k);
      const Gradient gradient = v.gradient->compute(v.ev, v.appearance->gradientTexture(v.error));
      const ShapePoseSystem sys =
          shapePoseSystem(v.fm, st.p, v.ev, gradient, v.error, params_.threads);
      reduced[k] = v.appearance->reduce(sys, gradient, *v.gradient, v.error, s);
    });
    for (const ReducedSystem& r : reduced) {  // in view order, as one thread would add them
      H += r.H;
      b += r.b;
    }
    // One shape, one prior on it.
    if (prior_.active()) ParameterPrior::add(prior_.shapePrecision(), st.p, 0, true, &H, &b);
    Increment d;
    d.warp = solveSymmetric(H, b);
    if (reduced[0].lambda_base.size() == 0) return d;  // lambda is not solved for
    d.appearance.resize(views_.size() * M_);
    for (size_t k = 0; k < views_.size(); ++k)
      d.appearance.segment(k * M_, M_) =
          reduced[k].lambda_base - reduced[k].lambda_of_warp * d.warp;
    return d;
  }

  void update(const Increment& d, FitState* st) const override {
    const int n = static_cast<int>(st->p.size());
    st->p += d.warp.head(n);
    st->offset = foldIncrement(st->offset, d.warp.tail<6>());
    if (d.appearance.size()) st->lambda += d.appearance;
  }

  // Every view on the fit's threads, as the iterations' steps are; the sums in view order.
  StateError stateError(FitState* st) override {
    const size_t views = views_.size();
    std::vector<std::string> failures(views);
    std::vector<Eigen::VectorXd> lambdas(views);
    std::vector<double> rms(views, 0.0), visible(views, 1.0);
    forEachView([&](size_t k) {
      View& v = *views_[k];
      FitState s = viewState(*st, k);
      const WarpEvaluation ev =
          evaluateWarp25d(v.fm, v.features, s, params_.max_outside_fraction, params_.threads);
      if (!ev.failure.empty()) {
        failures[k] = ev.failure;
        return;
      }
      v.appearance->prepareReport(ev, &s);
      lambdas[k] = s.lambda;
      const Eigen::VectorXf E = appearanceInstance(v.fm, s.lambda, params_.threads) - ev.warped;
      if (v.weighting) {
        const RobustWeights rw = (*v.weighting)(ev, E);
        rms[k] = weightedRms(E, &rw.weights);
        visible[k] = 1.0 - double(rw.outliers.size()) / v.fm.sampleCount();
      } else {
        rms[k] = weightedRms(E, nullptr);
      }
    });
    StateError out;
    double sum = 0, seen = 0;
    for (size_t k = 0; k < views; ++k) {
      if (!failures[k].empty()) {
        out.failure = viewName(k) + failures[k];
        return out;
      }
      st->lambda.segment(k * M_, M_) = lambdas[k];
      sum += rms[k] * rms[k];
      seen += visible[k];
    }
    out.error = std::sqrt(sum / views);
    out.visible_fraction = seen / views;
    return out;
  }

  std::vector<Eigen::Vector2d> landmarksOf(const FitState& st) const override {
    const Model& model = reference_;
    return projectedPosedInstance(model, st.p, st.offset);
  }

  // Camera 1's description; lambda holds every view's, one after the other.
  void describe(const FitState& st, FitResult* result) const override {
    describeGeometry(reference_, st, result);
    result->lambda = st.lambda;
  }

 private:
  // fn(k) for every view, the views on as many threads as the fit may use. A view's own pixel
  // loops keep their chunks (fitter/internal/parallel.h) and, inside this team, run them one
  // after another (OpenMP does not nest), so every sum is the one a serial run of the views
  // makes. An exception in a view is rethrown here, the first view's first.
  template <class Fn>
  void forEachView(Fn&& fn) const {
    const int views = static_cast<int>(views_.size());
    const int threads = std::min(effectiveThreads(params_.threads), views);
    if (threads <= 1) {  // no team: a view's loops keep their own (a nested team is made anew)
      for (int k = 0; k < views; ++k) fn(static_cast<size_t>(k));
      return;
    }
    std::vector<std::exception_ptr> errors(views);
#ifdef _OPENMP
#pragma omp parallel for num_threads(threads) schedule(static, 1)
#endif
    for (int k = 0; k < views; ++k) {
      try {
        fn(static_cast<size_t>(k));
      } catch (...) {
        errors[k] = std::current_exception();
      }
    }
    for (const std::exception_ptr& e : errors)
      if (e) std::rethrow_exception(e);
  }

  FitState viewState(const FitState& st, size_t k) const {
    FitState s;
    s.p = st.p;
    s.offset = st.offset;
    s.lambda = st.lambda.segment(k * M_, M_);
    return s;
  }
  std::string viewName(size_t k) const {
    return views_.size() > 1 ? "view " + std::to_string(k + 1) + ": " : "";
  }

  const Model& reference_;
  Params params_;
  ParameterPrior prior_;
  int M_;
  std::vector<std::unique_ptr<View>> views_;
  FitState evaluated_;  // the state of the last evaluateWarp
};

}  // namespace

MultiViewFitter::MultiViewFitter(const Model& model, const std::vector<RigView>& views,
                                 Params params, double size_sd)
    : params_(params) {
  if (views.empty()) throw Error("a multi-view fit needs at least one view");
  if (model.is2d() || is2dAlgorithm(params.algorithm))
    throw Error("a multi-view fit is of a 2.5D model by a 2.5D algorithm");
  if (!views[0].camera1_to_view.isIdentity())
    throw Error("the first view must be camera 1 of the rig (at the identity pose)");
  fits_size_ = views.size() >= 2 && size_sd > 0;
  const Model shape = fits_size_ ? withSizeMode(model, size_sd) : model;
  // The views share camera 1's frame and appearance (withView keeps them), so every view's
  // fitting data is camera 1's for its camera (FitModel::forCamera): prepared once, held once.
  for (const RigView& v : views) {
    Model seen = withView(shape, v.camera, v.camera1_to_view);
    views_.push_back(views_.empty()
                         ? std::make_shared<const FitModel>(std::move(seen), params.pixel_noise)
                         : views_[0]->forCamera(std::move(seen)));
  }
  // The Fitter's checks of the parameters and the model (appearance, robust scales).
  for (const auto& fm : views_) FitterInternals::sharing(fm, params_);
}

const Model& MultiViewFitter::viewModel(int k) const { return views_.at(k)->model(); }

MultiViewFitResult MultiViewFitter::fit(const std::vector<cv::Mat>& images,
                                        const InitialEstimate& start) const {
  if (images.size() != views_.size())
    throw Error(std::to_string(images.size()) + " images for a fit of " +
                std::to_string(views_.size()) + " views");
  std::vector<const FitModel*> fms;
  std::vector<cv::Mat> features;
  std::vector<int> present;  // the views with an image, in order
  for (size_t k = 0; k < views_.size(); ++k) {
    if (images[k].empty()) continue;
    const Model& m = views_[k]->model();
    if (images[k].cols != m.camera.width || images[k].rows != m.camera.height)
      throw Error("view " + std::to_string(k + 1) + "'s image is " +
                  std::to_string(images[k].cols) + "x" + std::to_string(images[k].rows) +
                  " but its camera is " + std::to_string(m.camera.width) + "x" +
                  std::to_string(m.camera.height));
    present.push_back(static_cast<int>(k));
    fms.push_back(views_[k].get());
    features.push_back(views_[k]->featuresOf(toGreyFloat(images[k])));
  }
  if (present.empty()) throw Error("a multi-view fit needs an image in at least one view");
  const FitModel& first = *views_[0];
  const int n = first.shapeCount(), M = first.appearanceCount();
  const int used = static_cast<int>(present.size());
  FitState st;
  st.p = Eigen::VectorXd::Zero(n);
  // A start of the model's own modes (a one-view fit's) begins at the mean size.
  if (start.p.size() == n || (fits_size_ && start.p.size() == n - 1))
    st.p.head(start.p.size()) = start.p;
  else if (start.p.size() != 0)
    throw Error("the initial estimate's shape parameters do not fit the model");
  // Every view's base pose is camera1_to_view composed with camera 1's, so one offset serves all.
  st.offset = first.model().base_pose.inverse() * start.pose;
  st.lambda = Eigen::VectorXd::Zero(M * used);
  if (start.lambda.size() == M)
    for (int j = 0; j < used; ++j)
      st.lambda.segment(j * M, M) = first.lambdaFromModel(start.lambda);

  MultiViewIteration iteration(first.model(), fms, features, params_);
  MultiViewFitResult out;
  out.fit = runFit(iteration, st, params_);
  out.fit.level_iterations = {out.fit.iterations};
  if (fits_size_) out.size_ratio = sizeRatio(first.model().pdm, out.fit.p);
  const Eigen::VectorXd all = out.fit.lambda;
  const RigidTransform offset = first.model().base_pose.inverse() * out.fit.head_pose.pdm_to_camera;
  out.view_lambda.assign(views_.size(), Eigen::VectorXd());
  out.view_error.assign(views_.size(), NAN);
  for (size_t k = 0; k < views_.size(); ++k) {
    const Model& m = views_[k]->model();
    out.view_landmarks.push_back(describeFit(m, out.fit.p, m.base_pose * offset).landmarks);
  }
  if (all.size() != M * used) return out;  // no appearance was solved for
  for (int j = 0; j < used; ++j) {
    const int k = present[j];
    FitState s;
    s.p = out.fit.p;
    s.offset = offset;
    s.lambda = all.segment(j * M, M);
    out.view_lambda[k] = views_[k]->lambdaToModel(s.lambda);
    const WarpEvaluation ev = evaluateWarp25d(*views_[k], features[j], s, 1.0);
    if (ev.failure.empty())
      out.view_error[k] = weightedRms(
          Eigen::VectorXf(appearanceInstance(*views_[k], s.lambda, 1) - ev.warped), nullptr);
  }
  out.fit.lambda = out.view_lambda[present[0]];
  return out;
}

}  // namespace aam25d
