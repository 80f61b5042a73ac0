#include "fitter/tools/fit_start.h"

#include <algorithm>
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
  return startFrom(model, *found);
}

std::vector<StartCandidate> DlibStart::candidates(const Model& model, const cv::Mat& image,
                                                  int max_count) const {
  std::vector<StartCandidate> out;
#if AAM25D_WITH_DLIB
  auto& dlib = static_cast<DlibLandmarkSource&>(*source);
  for (const FaceDetector::Candidate& c : dlib.detector().candidates(image, max_count, 0)) {
    const Landmarks2D found = dlib.landmarksIn(image, c.box);
    if (found.points.size() != 68) continue;
    out.push_back({startFrom(model, found), c.box, c.detected});
  }
#else
  (void)model, (void)image, (void)max_count;
#endif
  return out;
}

InitialEstimate DlibStart::startFrom(const Model& model, const Landmarks2D& found) const {
  std::vector<int> vertices;
  std::vector<Eigen::Vector2d> points;
  for (const auto& [vertex, ibug] : shared) {
    vertices.push_back(vertex);
    points.push_back(found.points[ibug]);
  }
  InitialEstimate start = initialEstimateFromPoints(model, vertices, points);
  // iBUG-68's outer eye corners (36, 45): the face's scale in the image.
  const double eyes = (found.points[36] - found.points[45]).norm();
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

std::vector<AutomaticStart> AutomaticStarts::candidates(const Model& model,
                                                        const cv::Mat& image) const {
  std::vector<AutomaticStart> out;
  if (dlib_)
    for (StartCandidate& c : dlib_->candidates(model, image, kMaxStartCandidates))
      out.push_back({std::move(c), {"dlib", {}, ""}});
  const bool detected = std::any_of(out.begin(), out.end(),
                                    [](const AutomaticStart& s) { return s.candidate.detected; });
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
  const std::vector<AutomaticStart> found = candidates(fitter.model(), image);
  std::vector<StartCandidate> starts;
  for (const AutomaticStart& s : found) starts.push_back(s.candidate);
  std::optional<CandidateFit> f = fitCandidates(fitter, image, starts);
  if (!f) return std::nullopt;
  const AutomaticStart& chosen = found[f->index];
  return Found{std::move(f->fit), chosen.candidate.start, chosen.origin,
               static_cast<int>(found.size())};
}

}  // namespace aam25d
