#include "fitter/tracker.h"

namespace aam25d {

Tracker::Tracker(const Fitter& fitter, const FaceDetector& detector, TrackerParams params)
    : fitter_(fitter), detector_(detector), params_(params) {}

bool Tracker::acceptable(const FitResult& r) const {
  return r.status != FitStatus::kDiverged && r.status != FitStatus::kNoFace &&
         r.error <= params_.max_error;
}

TrackedFrame Tracker::track(const cv::Mat& frame) {
  TrackedFrame out;
  if (previous_) {
    out.fit = fitter_.fit(frame, *previous_);
    if (acceptable(out.fit)) {
      previous_ = InitialEstimate{out.fit.head_pose.pdm_to_camera, out.fit.p, out.fit.lambda};
      return out;
    }
  }
  out.redetected = true;
  cv::Rect box;
  const std::optional<InitialEstimate> start =
      detectInitialEstimate(fitter_.model(), detector_, frame, &box);
  if (start) out.detection = box;
  if (!start) {
    out.fit = FitResult{};
    out.fit.status = FitStatus::kNoFace;
    out.fit.message = "no face detected";
    out.lost = true;
    previous_.reset();
    return out;
  }
  out.fit = fitter_.fit(frame, *start);
  out.lost = !acceptable(out.fit);
  if (out.lost)
    previous_.reset();
  else
    previous_ = InitialEstimate{out.fit.head_pose.pdm_to_camera, out.fit.p, out.fit.lambda};
  return out;
}

}  // namespace aam25d
