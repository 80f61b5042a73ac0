#pragma once
// Tracking in a video (paper section 6.5): each frame's fit starts from the previous frame's
// result; when a fit diverges, ends with an error above a threshold, or there is no previous
// result, the face is detected again and the fit restarts from the detection (every box the
// detector found or nearly found, the best fit kept: fitter/start_candidates.h).
#include <opencv2/core.hpp>
#include <optional>

#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"

namespace aam25d {

struct TrackerParams {
  // A frame whose fit of a grey model ends with an RMS error (grey levels) above this is
  // re-detected and fitted again; infinity disables the test.
  double max_error = 30.0;
  // The same test for a feature model (common/features.h), whose errors are not in grey levels:
  // the threshold is this many times the model's residual sigma (fitter/internal/parameter_prior.h
  // residualVariance, in the feature's units). 30 grey levels are 5.6 sigmas of a grey model
  // of IMM (sigma 5.3), so a feature model gets as many of its own.
  double feature_max_error_sigmas = 30.0 / 5.3;
  // The MAP prior weight of the frames started from the previous frame's fit (unset: the
  // fitter's, as for detections and seeds). The previous fit, itself started by a MAP fit,
  // already holds the shape near the model. Default 0: on franck.mp4 (4800 frames, ESFA) the
  // tracked frames are 2.03 +- 0.47 px from dlib's points at 0, 2.23 at 300, 2.24 at the
  // model's weight, with no re-detection in any case.
  std::optional<double> tracked_prior_weight = 0.0;
  // Whether the frames started from the previous frame's fit run the model's coarse levels
  // too; detections and seeds always do (Params::coarse_to_fine). The previous frame's fit is
  // already close, and the finest level alone is the fastest.
  bool tracked_coarse_to_fine = false;
  // The frames started from the previous frame's fit stop when an update moves no landmark by
  // more than this many pixels (Params::landmark_tolerance_px); 0: their fitter's own rules
  // alone (the epsilon and the stall window). The previous frame's fit starts them close, and
  // the iterations after the landmarks settle only refine the error: on franck.mp4 (ESFA, the
  // tracking experiment's model, 4800 frames) 17.9 iterations per frame without it, 10.0 at
  // 0.01 px, 6.6 at 0.03, 4.1 at 0.1, and 1.50 +- 0.47 px from dlib's points in every case
  // (the median fit 11.1, 8.3, 5.1 and 3.2 ms; docs/results/exp6-tracking.md).
  double tracked_landmark_tolerance_px = 0.1;
  // A frame started from the previous fit whose shape parameters end implausibly far from the
  // model's mean, the squared Mahalanobis distance sum_i p_i^2 / var_i above the chi-square
  // quantile of this many normal sigmas (implausibleShapeDistance), is fitted again from the
  // same start with the fitter's prior weight, which holds the shape back. Without a prior the
  // tracked frames follow the face closest, but nothing stops a drift into a wrong minimum:
  // on franck.mp4 (ESFA, 15 modes) the jaw slid onto the neck for 70 frames, distances up to
  // 865 where the median frame has 21. At 8 sigmas (a distance of 113 for 15 modes) 17 frames
  // are fitted again and the drift is gone (2.16 -> 2.01 px mean from dlib's points); at 6
  // (75) the test also takes 104 frames of real expressions of this unseen face, which the
  // prior pulls towards the mean (2.04 px). Infinity disables the test; a 2D model's shape is
  // tested the same way. Unused when tracked frames fit at the fitter's weight anyway.
  double implausible_shape_sigmas = 8.0;
};

// The squared Mahalanobis distance of a model's shape parameters from its mean shape.
double shapeDistanceSquared(const Model& model, const Eigen::VectorXd& p);
// The distance above which TrackerParams::implausible_shape_sigmas calls a shape of `modes`
// modes implausible: the chi-square quantile with that tail (Wilson-Hilferty's approximation).
double implausibleShapeDistance(int modes, double sigmas);

struct TrackedFrame {
  FitResult fit;
  bool redetected = false;  // the fit restarted from a new detection
  // The tracked fit ended with an implausible shape and was fitted again with the prior
  // (TrackerParams::implausible_shape_sigmas).
  bool refitted = false;
  bool lost = false;  // no usable fit in this frame (no face, or the refit failed too)
  std::optional<cv::Rect> detection;  // the detection a re-detected frame started from
};

// Holds the tracking state (the previous frame's parameters); the fitter and the detector are
// shared and read-only.
class Tracker {
 public:
  Tracker(const Fitter& fitter, const FaceDetector& detector, TrackerParams params = {});
  TrackedFrame track(const cv::Mat& frame);
  void reset() {
    previous_.reset();
    seeded_ = false;
  }
  // Starts the next frame from this estimate instead of the detector (e.g. given landmarks).
  // The seed is fitted like a detection (the fitter's own prior weight).
  void seed(const InitialEstimate& start) {
    previous_ = start;
    seeded_ = true;
  }
  // The state the tracker was in after a frame that ended with `fit` (`lost`: its
  // TrackedFrame::lost), e.g. a video resumed from its last finished frame: the next frame
  // starts from that fit as a tracked frame, or is re-detected when the frame was lost. The
  // tracker holds nothing else between frames, so the next frame's fit is the one it would have
  // been without the stop.
  void restore(const FitResult& fit, bool lost);

 private:
  bool acceptable(const FitResult& r) const;
  const Fitter& fitter_;
  std::optional<Fitter> tracked_fitter_;  // TrackerParams::tracked_prior_weight and levels
  std::optional<Fitter> refit_fitter_;    // the tracked frames' levels at the fitter's weight
  const FaceDetector& detector_;
  TrackerParams params_;
  double max_error_ = 0;           // in the model's units
  double max_shape_distance_ = 0;  // squared Mahalanobis distance; implausible above
  std::optional<InitialEstimate> previous_;
  bool seeded_ = false;  // previous_ is a seed, not a fit
};

}  // namespace aam25d
