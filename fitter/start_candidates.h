#pragma once
// Starts from every box a face detector found or nearly found, and the fit that chooses among
// them. A face turned by about 30 degrees often scores just below a detector's threshold, and
// a patch of background sometimes above it; the model tells them apart (Fitter::fitBest: the
// fit that leaves the smallest share of the sampled texture unexplained), a detection first.
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "common/face_detector.h"
#include "common/model.h"
#include "fitter/fitter.h"
#include "fitter/types.h"

namespace aam25d {

struct StartCandidate {
  InitialEstimate start;
  std::optional<cv::Rect> box;  // the detector's box it came from, where it came from one
  bool detected = true;         // the detector decided on a face there; else a near miss
};

// At most this many candidates per detector: each costs a fit of the coarsest level.
constexpr int kMaxStartCandidates = 3;

// The largest unexplained share (Fitter::FitChoice) of a fit from a box no detector decided is
// a face, for it to count as one: at the coarsest level the fits' shares were 0.14-0.45 on
// IMM's unseen persons (median 0.28, 180 images), 0.05-0.23 on the faces of scripts/demo.sh's
// renders and 0.70-0.88 on the background patches dlib nearly took there.
constexpr double kNearMissMaxShare = 0.6;

// The mean shape placed in each box `detector` found or nearly found (FaceDetector::candidates)
// with the model's relation for that detector, the likeliest first.
std::vector<StartCandidate> boxStartCandidates(const Model& model, const FaceDetector& detector,
                                               const cv::Mat& image,
                                               int max_count = kMaxStartCandidates);

// Whether a detector decided on a face in any of `candidates`.
bool anyDetected(const std::vector<StartCandidate>& candidates);

struct CandidateFit {
  FitResult fit;
  size_t index = 0;  // the candidate the fit went on from
};

// The fit of `image` from the likeliest candidate, or nullopt when there is no face: no
// candidate, or near misses alone whose best fit leaves more than kNearMissMaxShare of the
// image unexplained. A lone detection is fitted as it is. The detections are fitted first; the
// near misses compete (Fitter::fitBest over every candidate) only when the best detection's
// fit leaves more than kNearMissMaxShare unexplained (a background patch the detector took).
std::optional<CandidateFit> fitCandidates(const Fitter& fitter, const cv::Mat& image,
                                          const std::vector<StartCandidate>& candidates);

}  // namespace aam25d
