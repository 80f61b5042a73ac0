#include "fitter/tools/fit_images.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/image_file.h"
#include "common/progress.h"
#include "datasets/exif_focal.h"
#include "datasets/landmark_io.h"
#include "fitter/tools/fit_output.h"

namespace aam25d {

namespace fs = std::filesystem;

namespace {

FitRecord fitImage(FitContext& ctx, const Input& in, const cv::Mat& image,
                   const FitterCache::Prepared& prepared, bool single) {
  FitRecord r;
  r.image = in.path;
  r.image_size = image.size();
  const Fitter& fitter = *prepared.fitter;
  setCamera(prepared, &r);
  const Clock::time_point t0 = Clock::now();
  InitialEstimate start;
  if (ctx.options.init == InitKind::kLandmarks) {
    start = landmarkStart(fitter.model(), in);
    r.init = "landmarks";
  } else {
    std::optional<AutomaticStarts::Found> found = ctx.starts->fit(fitter, image);
    if (!found) {
      if (single) throw Error("no face detected in '" + in.path + "'");
      r.init = ctx.starts->lastInChain();
      r.fit.status = FitStatus::kNoFace;
      r.fit.algorithm = ctx.options.params.algorithm;
      r.fit.message = "no face detected";
      r.time_ms = millisecondsSince(t0);
      return r;
    }
    r.init = found->origin.init;
    r.detection = found->origin.detection;
    r.detector = found->origin.detector;
    r.starts_tried = found->starts_tried;
    r.fit = std::move(found->fit);
    r.time_ms = millisecondsSince(t0);
    return r;
  }
  r.fit = fitter.fit(image, start);
  r.time_ms = millisecondsSince(t0);
  return r;
}

void writeImageOutputs(FitContext& ctx, const Input& in, const cv::Mat& image,
                       const Model& fitted_model, const FitRecord& r) {
  const fs::path out(ctx.options.out_dir);
  const std::string pts = (out / (in.stem + ".pts")).string();
  if (r.fit.status != FitStatus::kNoFace) {
    writePts(pts, fitLandmarks(*ctx.model, r.fit));
  } else {
    std::error_code ec;
    fs::remove(pts, ec);  // a stale fit of an earlier run would contradict the JSON
  }
  if (ctx.options.overlay)
    writeImageFile((out / (in.stem + "_overlay.png")).string(),
                   drawFitOverlay(image, fitted_model, r));
  writeJsonFile((out / (in.stem + ".json")).string(), fitRecordJson(r));
}

}  // namespace

void fitImages(FitContext& ctx, const std::vector<const Input*>& images, bool single,
               Summary* summary) {
  if (images.empty()) return;
  std::optional<ProgressLine> progress;
  if (images.size() > 1) progress.emplace("fitting", ctx.options.verbosity == 0);
  for (size_t i = 0; i < images.size(); ++i) {
    throwIfInterrupted();
    const Input& in = *images[i];
    const cv::Mat image = readImageFile(in.path);
    const FitterCache::Prepared prepared =
        preparedFitter(ctx, image.size(), in.path, exifFocalPx(in.path, image.cols, image.rows));
    const FitRecord r = fitImage(ctx, in, image, prepared, single);
    writeImageOutputs(ctx, in, image, prepared.fitter->model(), r);
    if (ctx.options.verbosity >= 2) printRecordLine(r);
    summary->add(r);
    ++summary->inputs;
    if (progress) progress->update(static_cast<int>(i + 1), static_cast<int>(images.size()));
  }
  if (progress) progress->finish();
}

}  // namespace aam25d
