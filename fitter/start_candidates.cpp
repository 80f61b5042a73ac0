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
  std::vector<InitialEstimate> starts;
  for (const StartCandidate& c : candidates) starts.push_back(c.start);
  Fitter::FitChoice choice;
  CandidateFit out{fitter.fitBest(image, starts, &choice), 0};
  out.index = choice.index;
  // A near miss alone holds a face only where the model explains the image.
  if (!anyDetected(candidates) && choice.share > kNearMissMaxShare) return std::nullopt;
  return out;
}

}  // namespace aam25d
