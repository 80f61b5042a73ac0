#pragma once
// The automatic start of a fit: the one policy behind aam25d-fit's --init auto|detector|dlib
// (its images, videos and a rig's views), the Python module's fit(image) without a start, and a
// C++ user's AutomaticStarts::fit. dlib's 68 points first where dlib can start the model (placed
// by PnP on the points the model's landmark scheme shares with iBUG-68), then every box the face
// detector found or nearly found with the mean shape at the box relation the model measured,
// then the cascade when dlib's own search decided on no face; the fit the model explains best
// is kept (fitter/start_candidates.h). dlib is optional at build time (AAM25D_WITH_DLIB): without
// it the chain is the cascade alone.
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "common/face_detector.h"
#include "common/model.h"
#include "fitter/fitter.h"
#include "fitter/start_candidates.h"
#include "fitter/types.h"

namespace aam25d {

// How a fit starts. kLandmarks is a front end's own (it reads landmark files); AutomaticStarts
// then only provides the detector of a video's re-detections.
enum class InitKind { kAuto, kDetector, kLandmarks, kDlib };
const char* initKindName(InitKind kind);
// The kind called `name` ("auto", "detector", "landmarks", "dlib"), or nullopt.
std::optional<InitKind> initKindFromName(const std::string& name);

// The face detectors (common/face_detector.h names them) and the default one: dlib's HOG
// detector where built in. On IMM's unseen persons (exp7, ESFA with levels) its start ends as
// close as the cascade's (73.9 against 75.0 % within 7.5 px, 2 of 180 images; the same median
// RMS) in 87 instead of 149 ms per image: the cascade's multi-scale search is slower.
#if AAM25D_WITH_DLIB
inline constexpr char kDefaultDetector[] = "dlib";
#else
inline constexpr char kDefaultDetector[] = "haar";
#endif

// Whether this build has the detector called `name` (dlib's is optional: AAM25D_WITH_DLIB).
bool isFaceDetectorBuilt(const std::string& name);
// The detector called `name` (kFaceDetectorNames); throws Error for another name, or for dlib
// in a build without it.
std::unique_ptr<FaceDetector> makeFaceDetector(const std::string& name);

// Why `init` cannot start `model` (dlib: too few points shared with iBUG-68, no dlib in this
// build), or nullopt when it can. A front end checks it before the run; AutomaticStarts throws
// Error with this text.
std::optional<std::string> startProblem(const Model& model, InitKind init);

// What a start came from: "dlib" or "detector" (and then the box and the detector's name).
struct StartOrigin {
  std::string init;
  std::optional<cv::Rect> detection;
  std::string detector;
};

// The default of StartOptions::shape_sd (aam25d-fit --start-shape).
inline constexpr double kDefaultStartShapeSd = 0.03;

struct StartOptions {
  InitKind init = InitKind::kAuto;
  std::string detector = kDefaultDetector;  // of the detector start and of re-detections
  // dlib starts: keep dlib's points as soft constraints through the fit, each with this
  // standard deviation as a share of dlib's outer-eye-corner distance; 0: none; nullopt
  // (default): the model's own (Model::anchor_sd: an in-the-wild model's), else none.
  std::optional<double> anchor_sd;
  // The face detector is made even where the start does not use it (a video's re-detections
  // under --init dlib or landmarks).
  bool with_detector = false;
  // dlib starts: the model's shape and pose fitted to dlib's points under the shape prior
  // (initialEstimateWithShape), their noise this share of dlib's outer-eye-corner distance;
  // 0: the mean shape at their pose.
  double shape_sd = kDefaultStartShapeSd;
};

// The automatic starts of one model. Thread-safe: the detectors run under a lock, the fits
// (Fitter is read-only) in parallel.
class AutomaticStarts {
 public:
  // Throws Error when the options cannot start the model (startProblem) or dlib's predictor
  // cannot be read.
  explicit AutomaticStarts(const Model& model, const StartOptions& options = {});
  ~AutomaticStarts();
  AutomaticStarts(const AutomaticStarts&) = delete;
  AutomaticStarts& operator=(const AutomaticStarts&) = delete;

  // A start an image fit may take and what the record says of it.
  struct Start {
    StartCandidate candidate;
    StartOrigin origin;
  };
  // The starts an image fit chooses from: dlib's in each box its detector found or nearly
  // found where it is set up (dlib, auto), then the detector's (detector, auto): at most
  // kMaxStartCandidates per detector, the likeliest first; the cascade's too when dlib decided
  // on no face. Empty when nothing came near. `model` is the fitted one (its camera).
  std::vector<Start> candidates(const Model& model, const cv::Mat& image) const;

  // The fit of `image` from its candidates (fitCandidates), or nullopt when there is no face.
  struct Found {
    FitResult fit;
    InitialEstimate start;  // the start the fit went on from
    StartOrigin origin;
    int starts_tried = 0;
  };
  std::optional<Found> fit(const Fitter& fitter, const cv::Mat& image) const;

  // dlib's start of `image` alone (a video's first frame), or nullopt when dlib is not set up
  // or finds no face.
  std::optional<InitialEstimate> dlibStart(const Model& model, const cv::Mat& image) const;
  bool hasDlib() const;

  // The start the chain tries last ("dlib" or "detector"): what a record of no face names.
  const char* lastInChain() const;

  // The detector of re-detections, or null when none was made. Not thread-safe itself.
  const FaceDetector* detector() const { return detector_.get(); }

 private:
  struct Dlib;
  InitKind init_;
  std::unique_ptr<Dlib> dlib_;
  std::unique_ptr<FaceDetector> detector_;
  std::unique_ptr<FaceDetector> fallback_detector_;  // auto with the dlib detector: the cascade
  mutable std::mutex mutex_;                         // the detectors are not thread-safe
};

}  // namespace aam25d
