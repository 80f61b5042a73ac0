#pragma once
// aam25d-fit's automatic starts (--init auto, detector, dlib): dlib's 68 points placed by PnP on
// the points the model's landmark scheme shares with iBUG-68, or a face detection and the mean
// shape at the box relation the model measured. One place for the chain (dlib, then the
// detector, then the cascade when dlib's own search found nothing), so that the image fits, the
// videos and the rig's views start alike.
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/face_detector.h"
#include "common/model.h"
#include "datasets/landmark_source.h"
#include "fitter/fitter.h"
#include "fitter/start_candidates.h"
#include "fitter/types.h"

namespace aam25d {

enum class InitKind { kAuto, kDetector, kLandmarks, kDlib };
const char* initKindName(InitKind kind);

// The face detector of the detector start and the videos' re-detections (--detector): dlib's
// HOG detector where built in. On IMM's unseen persons (exp7, ESFA with levels) its start ends
// as close as the cascade's (73.9 against 75.0 % within 7.5 px, 2 of 180 images; the same
// median RMS) in 87 instead of 149 ms per image: the cascade's multi-scale search is slower.
#if AAM25D_WITH_DLIB
constexpr char kDefaultDetector[] = "dlib";
#else
constexpr char kDefaultDetector[] = "haar";
#endif

// "haar" or "dlib"; throws UsageError for another name or dlib in a build without it.
std::unique_ptr<FaceDetector> makeFaceDetector(const std::string& name);

// What a start came from: "dlib" or "detector" (and then the box and the detector's name).
struct StartOrigin {
  std::string init;
  std::optional<cv::Rect> detection;
  std::string detector;
};

// A start an image fit may take (AutomaticStarts::candidates) and what the record says of it.
struct AutomaticStart {
  StartCandidate candidate;
  StartOrigin origin;
};

// --init dlib (and auto): dlib's 68 points, of which the model's scheme shares `shared` (model
// vertex, iBUG-68 index).
struct DlibStart {
  // Whether dlib can start `model`: enough shared points, dlib built in, its predictor installed.
  static bool usable(const Model& model);
  // Throws UsageError when it cannot (too few shared points, no dlib in this build).
  DlibStart(const Model& model, double anchor_sd);
  // The start, or nullopt when dlib finds no face.
  std::optional<InitialEstimate> start(const Model& model, const cv::Mat& image) const;
  // A start in each of the boxes dlib's detector found or nearly found
  // (FaceDetector::candidates), at most `max_count`.
  std::vector<StartCandidate> candidates(const Model& model, const cv::Mat& image,
                                         int max_count) const;
  // The start from dlib's 68 points `found`.
  InitialEstimate startFrom(const Model& model, const Landmarks2D& found) const;

  static constexpr size_t kMinShared = 6;
  std::vector<std::pair<int, int>> shared;
  double anchor_sd = 0;
  std::unique_ptr<LandmarkSource> source;
};

// The automatic starts of one run (not --init landmarks, which reads files).
class AutomaticStarts {
 public:
  // `with_detector`: the face detector is needed even where the start does not use it (a
  // video's re-detections under --init dlib).
  AutomaticStarts(const Model& model, InitKind init, const std::string& detector, double anchor_sd,
                  bool with_detector);

  // The starts an image fit chooses from (fitter/start_candidates.h): dlib first where it is
  // set up (--init dlib, auto), then the detector (detector, auto; with --init dlib it exists
  // only to re-detect in videos); every box the detector found or nearly found (at most
  // kMaxStartCandidates per detector), the likeliest first; the cascade's too when dlib decided
  // on no face. Empty when nothing came near.
  std::vector<AutomaticStart> candidates(const Model& model, const cv::Mat& image) const;
  // The fit of `image` from its candidates (fitCandidates), or nullopt when there is no face.
  struct Found {
    FitResult fit;
    InitialEstimate start;  // the start the fit went on from
    StartOrigin origin;
    int starts_tried = 0;
  };
  std::optional<Found> fit(const Fitter& fitter, const cv::Mat& image) const;

  // The start the chain tries last ("dlib" or "detector"): what a record of no face names.
  const char* lastInChain() const {
    return detector_ && init_ != InitKind::kDlib ? "detector" : "dlib";
  }

  const DlibStart* dlib() const { return dlib_.get(); }
  const FaceDetector* detector() const { return detector_.get(); }

 private:
  InitKind init_;
  std::unique_ptr<DlibStart> dlib_;
  std::unique_ptr<FaceDetector> detector_;
  std::unique_ptr<FaceDetector> fallback_detector_;  // auto with --detector dlib: the cascade
};

}  // namespace aam25d
