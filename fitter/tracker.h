#pragma once
// Tracking in a video (paper section 6.5): each frame's fit starts from the previous frame's
// result; when a fit diverges, ends with an error above a threshold, or there is no previous
// result, the face is detected again and the fit restarts from the detection.
#include <opencv2/core.hpp>
#include <optional>

#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"

namespace aam25d {

struct TrackerParams {
  // A frame whose fit ends with an RMS error (grey levels) above this is re-detected and
  // fitted again; infinity disables the test.
  double max_error = 30.0;
};

struct TrackedFrame {
  FitResult fit;
  bool redetected = false;  // the fit restarted from a new detection
  bool lost = false;        // no usable fit in this frame (no face, or the refit failed too)
  std::optional<cv::Rect> detection;  // the detection a re-detected frame started from
};

// Holds the tracking state (the previous frame's parameters); the fitter and the detector are
// shared and read-only.
class Tracker {
 public:
  Tracker(const Fitter& fitter, const FaceDetector& detector, TrackerParams params = {});
  TrackedFrame track(const cv::Mat& frame);
  void reset() { previous_.reset(); }
  // Starts the next frame from this estimate instead of the detector (e.g. given landmarks).
  void seed(const InitialEstimate& start) { previous_ = start; }

 private:
  bool acceptable(const FitResult& r) const;
  const Fitter& fitter_;
  const FaceDetector& detector_;
  TrackerParams params_;
  std::optional<InitialEstimate> previous_;
};

}  // namespace aam25d
