#include "fitter/tools/fit_start.h"

#include <filesystem>

#include "common/cli.h"
#include "common/error.h"
#include "common/landmark_schemes.h"
#if AAM25D_WITH_DLIB
#include "datasets/dlib_face_detector.h"
#endif
#include "fitter/haar_face_detector.h"
#include "fitter/initial_estimate.h"

namespace aam25d {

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

std::unique_ptr<FaceDetector> makeFaceDetector(const std::string& name) {
  if (name == "haar") return std::make_unique<HaarFaceDetector>();
#if AAM25D_WITH_DLIB
  if (name == "dlib") return std::make_unique<DlibFaceDetector>();
#else
  if (name == "dlib")
    throw UsageError("--detector dlib: this build has no dlib (AAM25D_WITH_DLIB=OFF)");
#endif
  throw UsageError("--detector expects haar or dlib, got '" + name + "'");
}

bool DlibStart::usable(const Model& model) {
#if AAM25D_WITH_DLIB
  std::error_code ec;
  return sharedWithIbug68(model.landmark_scheme, model.landmark_count).size() >= kMinShared &&
         std::filesystem::is_regular_file(kDefaultDlibPredictorPath, ec);
#else
  (void)model;
  return false;
#endif
}

DlibStart::DlibStart(const Model& model, double anchor_sd)
    : shared(sharedWithIbug68(model.landmark_scheme, model.landmark_count)), anchor_sd(anchor_sd) {
  if (shared.size() < kMinShared)
    throw UsageError("--init dlib: the model's landmark scheme '" + model.landmark_scheme + "' (" +
                     std::to_string(model.landmark_count) + " points) shares " +
                     std::to_string(shared.size()) + " points with iBUG-68; at least " +
                     std::to_string(kMinShared) + " are needed");
#if AAM25D_WITH_DLIB
  source = std::make_unique<DlibLandmarkSource>();
#else
  throw UsageError("--init dlib: this build has no dlib (AAM25D_WITH_DLIB=OFF)");
#endif
}

std::optional<InitialEstimate> DlibStart::start(const Model& model, const cv::Mat& image) const {
  const std::optional<Landmarks2D> found = source->detect(image);
  if (!found || found->points.size() != 68) return std::nullopt;
  std::vector<int> vertices;
  std::vector<Eigen::Vector2d> points;
  for (const auto& [vertex, ibug] : shared) {
    vertices.push_back(vertex);
    points.push_back(found->points[ibug]);
  }
  InitialEstimate start = initialEstimateFromPoints(model, vertices, points);
  // iBUG-68's outer eye corners (36, 45): the face's scale in the image.
  const double eyes = (found->points[36] - found->points[45]).norm();
  if (anchor_sd > 0 && eyes > 0) start.anchors = {vertices, points, anchor_sd * eyes};
  return start;
}

AutomaticStarts::AutomaticStarts(const Model& model, InitKind init, const std::string& detector,
                                 double anchor_sd, bool with_detector)
    : init_(init) {
  if (init == InitKind::kDlib || (init == InitKind::kAuto && DlibStart::usable(model)))
    dlib_ = std::make_unique<DlibStart>(model, anchor_sd);
  if (init == InitKind::kDetector || init == InitKind::kAuto || with_detector)
    detector_ = makeFaceDetector(detector);
  if (dlib_ && detector_ && detector_->name() == "dlib")
    fallback_detector_ = makeFaceDetector("haar");
}

std::optional<InitialEstimate> AutomaticStarts::find(const Model& model, const cv::Mat& image,
                                                     StartOrigin* origin) const {
  // dlib first where it is set up (--init dlib, auto), then the detector (detector, auto; with
  // --init dlib it exists only to re-detect in videos).
  std::optional<InitialEstimate> s;
  if (dlib_) {
    s = dlib_->start(model, image);
    origin->init = "dlib";
  }
  if (!s && detector_ && init_ != InitKind::kDlib) {
    // dlib's HOG search has just found no face: the cascade may.
    const FaceDetector& detector =
        dlib_ && detector_->name() == "dlib" ? *fallback_detector_ : *detector_;
    cv::Rect box;
    s = detectInitialEstimate(model, detector, image, &box);
    origin->init = "detector";
    if (s) {
      origin->detection = box;
      origin->detector = detector.name();
    }
  }
  return s;
}

}  // namespace aam25d
