#include "fitter/automatic_start.h"

#include <algorithm>
#include <filesystem>
#include <utility>
#include <vector>

#include "common/error.h"
#include "common/landmark_schemes.h"
#if AAM25D_WITH_DLIB
#include "fitter/dlib_face_detector.h"
#include "fitter/dlib_landmark_source.h"
#endif
#include "fitter/haar_face_detector.h"
#include "fitter/initial_estimate.h"
#include "fitter/shape_start.h"

namespace aam25d {

namespace {

#if AAM25D_WITH_DLIB
constexpr bool kWithDlib = true;
#else
constexpr bool kWithDlib = false;
#endif

// dlib's start needs at least this many of the model's points among iBUG-68's.
constexpr size_t kMinSharedWithIbug68 = 6;

bool dlibPredictorInstalled() {
#if AAM25D_WITH_DLIB
  std::error_code ec;
  return std::filesystem::is_regular_file(kDefaultDlibPredictorPath, ec);
#else
  return false;
#endif
}

}  // namespace

const char* initKindName(InitKind kind) {
  switch (kind) {
    case InitKind::kAuto:
      return "auto";
    case InitKind::kDetector:
      return "detector";
    case InitKind::kLandmarks:
      return "landmarks";
    case InitKind::kDlib:
      return "dlib";
  }
  return "auto";
}

std::optional<InitKind> initKindFromName(const std::string& name) {
  for (InitKind kind :
       {InitKind::kAuto, InitKind::kDetector, InitKind::kLandmarks, InitKind::kDlib})
    if (name == initKindName(kind)) return kind;
  return std::nullopt;
}

bool isFaceDetectorBuilt(const std::string& name) {
  return name == "haar" || (name == "dlib" && kWithDlib);
}

std::unique_ptr<FaceDetector> makeFaceDetector(const std::string& name) {
  if (name == "haar") return std::make_unique<HaarFaceDetector>();
#if AAM25D_WITH_DLIB
  if (name == "dlib") return std::make_unique<DlibFaceDetector>();
#else
  if (name == "dlib")
    throw Error("the dlib detector: this build has no dlib (AAM25D_WITH_DLIB=OFF)");
#endif
  throw Error("face detector: expected haar or dlib, got '" + name + "'");
}

std::optional<std::string> startProblem(const Model& model, InitKind init) {
  if (init != InitKind::kDlib) return std::nullopt;
  const size_t shared = sharedWithIbug68(model.landmark_scheme, model.landmark_count).size();
  if (shared < kMinSharedWithIbug68)
    return "--init dlib: the model's landmark scheme '" + model.landmark_scheme + "' (" +
           std::to_string(model.landmark_count) + " points) shares " + std::to_string(shared) +
           " points with iBUG-68; at least " + std::to_string(kMinSharedWithIbug68) + " are needed";
#if !AAM25D_WITH_DLIB
  return std::string("--init dlib: this build has no dlib (AAM25D_WITH_DLIB=OFF)");
#endif
  return std::nullopt;
}

// dlib's 68 points, of which the model's scheme shares `shared` (model vertex, iBUG-68 index).
struct AutomaticStarts::Dlib {
  std::vector<std::pair<int, int>> shared;
  double anchor_sd = 0;
  double shape_sd = 0;
#if AAM25D_WITH_DLIB
  // Loaded on first use under --init auto (95 MB, a second or two: a front end that makes a
  // fitter per model should not pay it before its first automatic start); at once for dlib.
  std::unique_ptr<DlibLandmarkSource> loaded;
  DlibLandmarkSource& source() {
    if (!loaded) loaded = std::make_unique<DlibLandmarkSource>();
    return *loaded;
  }
#endif

  // The start from dlib's 68 points `found`.
  InitialEstimate startFrom(const Model& model, const Landmarks2D& found) const {
    std::vector<int> vertices;
    std::vector<Eigen::Vector2d> points;
    for (const auto& [vertex, ibug] : shared) {
      vertices.push_back(vertex);
      points.push_back(found.points[ibug]);
    }
    // iBUG-68's outer eye corners (36, 45): the face's scale in the image.
    const double eyes = (found.points[36] - found.points[45]).norm();
    InitialEstimate start = shape_sd > 0 && eyes > 0
                                ? initialEstimateWithShape(model, vertices, points, shape_sd * eyes)
                                : initialEstimateFromPoints(model, vertices, points);
    if (anchor_sd > 0 && eyes > 0) start.anchors = {vertices, points, anchor_sd * eyes};
    return start;
  }

  // A start in each of the boxes dlib's detector found or nearly found, at most `max_count`.
  std::vector<StartCandidate> candidates(const Model& model, const cv::Mat& image, int max_count) {
    std::vector<StartCandidate> out;
#if AAM25D_WITH_DLIB
    for (const FaceDetector::Candidate& c : source().detector().candidates(image, max_count, 0)) {
      const Landmarks2D found = source().landmarksIn(image, c.box);
      if (found.points.size() != 68) continue;
      out.push_back({startFrom(model, found), c.box, c.detected});
    }
#else
    (void)model, (void)image, (void)max_count;
#endif
    return out;
  }

  std::optional<InitialEstimate> start(const Model& model, const cv::Mat& image) {
#if AAM25D_WITH_DLIB
    const std::optional<Landmarks2D> found = source().detect(image);
    if (found && found->points.size() == 68) return startFrom(model, *found);
#else
    (void)model, (void)image;
#endif
    return std::nullopt;
  }
};

AutomaticStarts::AutomaticStarts(const Model& model, const StartOptions& options)
    : init_(options.init) {
  if (const std::optional<std::string> problem = startProblem(model, options.init))
    throw Error(*problem);
  const bool auto_dlib = options.init == InitKind::kAuto &&
                         sharedWithIbug68(model.landmark_scheme, model.landmark_count).size() >=
                             kMinSharedWithIbug68 &&
                         dlibPredictorInstalled();
  if (options.init == InitKind::kDlib || auto_dlib) {
    dlib_ = std::make_unique<Dlib>();
    dlib_->shared = sharedWithIbug68(model.landmark_scheme, model.landmark_count);
    dlib_->anchor_sd = options.anchor_sd.value_or(model.anchor_sd.value_or(0.0));
    dlib_->shape_sd = options.shape_sd;
#if AAM25D_WITH_DLIB
    if (options.init == InitKind::kDlib) dlib_->source();  // a missing predictor fails now
#endif
  }
  if (options.init == InitKind::kDetector || options.init == InitKind::kAuto ||
      options.with_detector)
    detector_ = makeFaceDetector(options.detector);
  if (dlib_ && detector_ && detector_->name() == "dlib")
    fallback_detector_ = makeFaceDetector("haar");
}

AutomaticStarts::~AutomaticStarts() = default;

std::vector<AutomaticStarts::Start> AutomaticStarts::candidates(const Model& model,
                                                                const cv::Mat& image) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Start> out;
  if (dlib_)
    for (StartCandidate& c : dlib_->candidates(model, image, kMaxStartCandidates))
      out.push_back({std::move(c), {"dlib", {}, ""}});
  const bool detected =
      std::any_of(out.begin(), out.end(), [](const Start& s) { return s.candidate.detected; });
  if (!detected && detector_ && init_ != InitKind::kDlib) {
    // dlib's HOG search has decided on no face: the cascade may.
    const FaceDetector& detector =
        dlib_ && detector_->name() == "dlib" ? *fallback_detector_ : *detector_;
    for (StartCandidate& c : boxStartCandidates(model, detector, image))
      out.push_back({c, {"detector", c.box, detector.name()}});
  }
  return out;
}

std::optional<AutomaticStarts::Found> AutomaticStarts::fit(const Fitter& fitter,
                                                           const cv::Mat& image) const {
  const std::vector<Start> found = candidates(fitter.model(), image);
  std::vector<StartCandidate> starts;
  for (const Start& s : found) starts.push_back(s.candidate);
  std::optional<CandidateFit> f = fitCandidates(fitter, image, starts);
  if (!f) return std::nullopt;
  const Start& chosen = found[f->index];
  return Found{std::move(f->fit), chosen.candidate.start, chosen.origin,
               static_cast<int>(found.size())};
}

std::optional<InitialEstimate> AutomaticStarts::dlibStart(const Model& model,
                                                          const cv::Mat& image) const {
  if (!dlib_) return std::nullopt;
  std::lock_guard<std::mutex> lock(mutex_);
  return dlib_->start(model, image);
}

bool AutomaticStarts::hasDlib() const { return dlib_ != nullptr; }

const char* AutomaticStarts::lastInChain() const {
  return detector_ && init_ != InitKind::kDlib ? "detector" : "dlib";
}

}  // namespace aam25d
