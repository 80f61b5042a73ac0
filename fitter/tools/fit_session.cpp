#include "fitter/tools/fit_session.h"

#include <cstdio>
#include <memory>
#include <utility>

#include "calib/calibration_io.h"
#include "common/cli.h"
#include "common/error.h"
#include "common/model_file.h"
#include "fitter/algorithms.h"
#include "fitter/automatic_start.h"
#include "fitter/fitter_cache.h"
#include "fitter/tools/fit_images.h"
#include "fitter/tools/fit_output.h"
#include "fitter/tools/fit_videos.h"
#include "fitter/tools/rig_fit.h"

namespace aam25d {

namespace {

Model loadedModel(const Options& o) {
  Model model = loadModel(o.model_path);
  if (!o.contour_slide) model.contour_curves.clear();
  return model;
}

CameraChoice cameraChoiceOf(const Options& o, const Model& model) {
  CameraChoice camera;
  if (o.camera_path.empty() && !o.focal_px) return camera;
  if (model.is2d())
    throw UsageError(std::string(o.focal_px ? "--focal" : "--camera") +
                     ": a 2D AAM has no camera (it fits images of any size as they are)");
  if (o.focal_px) {
    camera.kind = CameraChoice::Kind::kFocal;
    camera.focal_px = *o.focal_px;
    std::fprintf(stderr,
                 "aam25d-fit: warning: --focal %g: an uncalibrated camera (principal point at "
                 "the image centre, no distortion); the metric depth and size carry the focal "
                 "length's error\n",
                 *o.focal_px);
    return camera;
  }
  camera.kind = CameraChoice::Kind::kFile;
  camera.file = o.camera_path;
  camera.file_camera = readCameraIntrinsics(o.camera_path, 1);
  if (camera.file_camera.width <= 0 || camera.file_camera.height <= 0)
    throw Error(o.camera_path, "has no image size for camera 1 (image_size1 or image_size)");
  return camera;
}

}  // namespace

FitSession::FitSession(Options options) : model_(loadedModel(options)) {
  ctx_.options = std::move(options);
  Options& o = ctx_.options;
  if (model_.is2d() && !o.algorithm_given) o.params.algorithm = Algorithm::kSic2d;
  if (o.robust_scale_given && !isRobust(o.params.algorithm))
    std::fprintf(stderr,
                 "aam25d-fit: warning: --robust-scale only affects the robust algorithms "
                 "(%s), not %s\n",
                 algorithmNames([](const AlgorithmInfo& row) {
                   return row.weighting == Weighting::kRobust;
                 }).c_str(),
                 algorithmName(o.params.algorithm).c_str());
  ctx_.model = &model_;
  if (const std::optional<std::string> problem = startProblem(model_, o.init))
    throw UsageError(*problem);
  // A rig's fit (aam25d-fit --calib) prepares its own cameras' fitters.
  if (!o.rig_path.empty()) return;
  ctx_.fitters =
      std::make_unique<FitterCache>(model_, o.params, o.model_path, cameraChoiceOf(o, model_));
}

// The starts of images (not under --init landmarks) and of videos (their re-detections too).
// The face detector is made either way: an image's fit does not depend on whether it is.
void FitSession::makeStarts() {
  if (!ctx_.starts)
    ctx_.starts = std::make_unique<AutomaticStarts>(
        model_, startOptionsOf(ctx_.options, /*with_detector=*/true));
}

void FitSession::fitImages(const std::vector<const Input*>& images, bool single, Summary* summary) {
  if (images.empty()) return;
  if (ctx_.options.init != InitKind::kLandmarks) makeStarts();
  aam25d::fitImages(ctx_, images, single, summary);
}

void FitSession::fitVideo(const Input& video, const RunState& state, Summary* summary) {
  makeStarts();
  aam25d::fitVideo(ctx_, video, state, summary);
}

RunState FitSession::resumableState(const Input& video) const {
  return aam25d::resumableState(ctx_.options, video);
}

RunState FitSession::continuableState(const Input& video) const {
  return aam25d::continuableState(ctx_.options, video);
}

void FitSession::fitRig(const std::string& rig_path, const std::vector<std::string>& views,
                        const std::string& out_dir, Summary* summary) {
  RigFitOptions rig = rigFitOptionsOf(ctx_.options);
  rig.rig_path = rig_path;
  rig.views = views;
  rig.out_dir = out_dir;
  rig.resume = true;
  std::unique_ptr<RigFit> fit;
  try {
    fit = std::make_unique<RigFit>(rig, model_);  // this run's videos, continued
  } catch (const std::runtime_error&) {
    // Folders (never resumed: a UsageError), no run in out_dir, or one of other options (an
    // Error): afresh. A problem of the input itself is thrown again by this second check.
    rig.resume = false;
    fit = std::make_unique<RigFit>(rig, model_);
  }
  prepareOutputFolder(out_dir);
  Summary counts = fit->run();
  counts.inputs = 1;
  counts.videos = fit->videos() ? 1 : 0;
  summary->add(counts);
}

}  // namespace aam25d
