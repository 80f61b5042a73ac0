#include "fitter/start_candidates.h"

#include <algorithm>

#include "fitter/initial_estimate.h"

namespace aam25d {

std::vector<StartCandidate> boxStartCandidates(const Model& model, const FaceDetector& detector,
                                               const cv::Mat& image, int max_count) {
  const BoxRelation relation = boxRelationOf(model, detector.name());
  std::vector<StartCandidate> out;
  for (const FaceDetector::Candidate& c : detector.candidates(image, max_count))
    out.push_back({initialEstimateFromBox(model, cv::Rect2d(c.box), relation), c.box, c.detected});
  return out;
}

bool anyDetected(const std::vector<StartCandidate>& candidates) {
  return std::any_of(candidates.begin(), candidates.end(),
                     [](const StartCandidate& c) { return c.detected; });
}

std::optional<CandidateFit> fitCandidates(const Fitter& fitter, const cv::Mat& image,
                                          const std::vector<StartCandidate>& candidates) {
  if (candidates.empty()) return std::nullopt;
  if (candidates.size() == 1 && candidates[0].detected)
    return CandidateFit{fitter.fit(image, candidates[0].start), 0};
  // The detections first: one whose fit explains the image as a face's does stands, and the
  // near misses are not fitted. Compared with them by the share alone, a near miss on another
  // face or the background won 14 of the 20 failures of 113 held-out AFW photographs
  // (detections' shares 0.40-0.58, the near misses taken 0.25-0.48; one pair 0.75 and 0.65).
  std::vector<InitialEstimate> starts;
  std::vector<size_t> detected;
  for (size_t i = 0; i < candidates.size(); ++i)
    if (candidates[i].detected) {
      starts.push_back(candidates[i].start);
      detected.push_back(i);
    }
  Fitter::FitChoice choice;
  if (!starts.empty() && starts.size() < candidates.size()) {
    CandidateFit out{fitter.fitBest(image, starts, &choice), detected[choice.index]};
    if (choice.share <= kNearMissMaxShare) return out;
  }
  starts.clear();
  for (const StartCandidate& c : candidates) starts.push_back(c.start);
  CandidateFit out{fitter.fitBest(image, starts, &choice), 0};
  out.index = choice.index;
  // A near miss alone holds a face only where the model explains the image.
  if (!anyDetected(candidates) && choice.share > kNearMissMaxShare) return std::nullopt;
  return out;
}

}  // namespace aam25d
