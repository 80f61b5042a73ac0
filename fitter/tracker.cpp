#include "fitter/tracker.h"

#include <algorithm>
#include <cmath>

#include "fitter/internal/fitter_internals.h"
#include "fitter/internal/parameter_prior.h"
#include "fitter/start_candidates.h"

namespace aam25d {
namespace {

// The next frame starts where this one ended: the pose (2.5D) or the similarity (2D), p, lambda.
InitialEstimate startFrom(const FitResult& r) {
  InitialEstimate next{r.head_pose.pdm_to_camera, r.p, r.lambda};
  next.similarity = r.similarity;
  return next;
}

}  // namespace

double shapeDistanceSquared(const Model& model, const Eigen::VectorXd& p) {
  const Eigen::VectorXd& var = model.is2d() ? model.pdm2d.variances : model.pdm.variances;
  double d = 0;
  for (int i = 0; i < std::min<int>(p.size(), var.size()); ++i)
    if (var(i) > 0) d += p(i) * p(i) / var(i);
  return d;
}

double implausibleShapeDistance(int modes, double sigmas) {
  if (!std::isfinite(sigmas) || modes <= 0) return INFINITY;
  const double k = 2.0 / (9.0 * modes);
  const double root = std::max(0.0, 1 - k + sigmas * std::sqrt(k));
  return modes * root * root * root;
}

Tracker::Tracker(const Fitter& fitter, const FaceDetector& detector, TrackerParams params)
    : fitter_(fitter), detector_(detector), params_(params) {
  const double sigma = std::sqrt(residualVariance(fitter.model()));
  if (fitter.model().features == FeatureType::kGrey)
    max_error_ = params_.max_error;
  else  // a model without a residual (every texture inside its modes) has no scale: no test
    max_error_ = sigma > 0 ? params_.feature_max_error_sigmas * sigma : INFINITY;
  Params p = fitter.params();
  if (params_.tracked_prior_weight) p.prior_weight = *params_.tracked_prior_weight;
  p.coarse_to_fine = params_.tracked_coarse_to_fine;
  p.landmark_tolerance_px = params_.tracked_landmark_tolerance_px;
  tracked_fitter_.emplace(FitterInternals::sharing(FitterInternals::fitModel(fitter), p));
  max_shape_distance_ =
      implausibleShapeDistance(fitter.model().shapeModeCount(), params_.implausible_shape_sigmas);
  if (std::isfinite(max_shape_distance_) && params_.tracked_prior_weight) {
    Params refit = p;
    refit.prior_weight = fitter.params().prior_weight;  // unset: the model's
    refit_fitter_.emplace(FitterInternals::sharing(FitterInternals::fitModel(fitter), refit));
  }
}

bool Tracker::acceptable(const FitResult& r) const {
  return r.status != FitStatus::kDiverged && r.status != FitStatus::kNoFace &&
         r.error <= max_error_;
}

void Tracker::restore(const FitResult& fit, bool lost) {
  seeded_ = false;
  if (lost)
    previous_.reset();
  else
    previous_ = startFrom(fit);
}

TrackedFrame Tracker::track(const cv::Mat& frame) {
  TrackedFrame out;
  if (previous_) {
    const Fitter& f = tracked_fitter_ && !seeded_ ? *tracked_fitter_ : fitter_;
    const bool tracked = !seeded_;
    seeded_ = false;
    out.fit = f.fit(frame, *previous_);
    if (tracked && refit_fitter_ && acceptable(out.fit) &&
        shapeDistanceSquared(fitter_.model(), out.fit.p) > max_shape_distance_) {
      out.fit = refit_fitter_->fit(frame, *previous_);
      out.refitted = true;
    }
    if (acceptable(out.fit)) {
      previous_ = startFrom(out.fit);
      return out;
    }
  }
  out.redetected = true;
  // Every box the detector found or nearly found; the fit the model explains best.
  const std::vector<StartCandidate> candidates =
      boxStartCandidates(fitter_.model(), detector_, frame);
  std::optional<CandidateFit> found = fitCandidates(fitter_, frame, candidates);
  if (!found) {
    out.fit = FitResult{};
    out.fit.status = FitStatus::kNoFace;
    out.fit.message = "no face detected";
    out.lost = true;
    previous_.reset();
    return out;
  }
  out.detection = candidates[found->index].box;
  out.fit = std::move(found->fit);
  out.lost = !acceptable(out.fit);
  if (out.lost)
    previous_.reset();
  else
    previous_ = startFrom(out.fit);
  return out;
}

}  // namespace aam25d
