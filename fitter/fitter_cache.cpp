#include "fitter/fitter_cache.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "common/error.h"
#include "fitter/camera_rescale.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/fitter_internals.h"

namespace aam25d {

double defaultFocalPx(int width, int height) {
  return 0.5 * std::max(width, height) / std::tan(0.5 * kDefaultFieldOfViewDeg * M_PI / 180.0);
}

Camera focalCamera(double focal_px, int width, int height) {
  Camera c;
  c.K << focal_px, 0, 0.5 * (width - 1), 0, focal_px, 0.5 * (height - 1), 0, 0, 1;
  c.D = Eigen::VectorXd::Zero(5);
  c.width = width;
  c.height = height;
  return c;
}

FitterCache::FitterCache(const Model& model, const Params& params, const std::string& model_path,
                         CameraChoice camera, size_t capacity)
    : model_(model),
      params_(params),
      model_path_(model_path),
      camera_(std::move(camera)),
      capacity_(std::max<size_t>(1, capacity)) {
  const bool file = camera_.kind == CameraChoice::Kind::kFile;
  const Camera& base = file ? camera_.file_camera : model.camera;
  get(base.width, base.height, file ? camera_.file : model_path);
}

namespace {

bool sameCamera(const Camera& a, const Camera& b) {
  return a.width == b.width && a.height == b.height && a.K == b.K && a.D.size() == b.D.size() &&
         a.D == b.D;
}

std::string number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", x);
  return text;
}

}  // namespace

FitterCache::Prepared FitterCache::get(int width, int height, const std::string& input,
                                       std::optional<double> stated_focal_px) {
  CameraOrigin origin;
  std::string warning;
  // A 2D AAM has no camera: one fitter for every image size.
  const Camera camera = model_.is2d()
                            ? model_.camera
                            : cameraFor(width, height, input, stated_focal_px, &origin, &warning);
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (!sameCamera(it->camera, camera)) continue;
    entries_.splice(entries_.begin(), entries_, it);  // now the most recently used
    Prepared found = entries_.front().prepared;
    found.made = false;
    found.warning.clear();
    return found;
  }
  // A cached fitter's precomputation serves every camera of the model (FitModel::forCamera).
  const std::shared_ptr<const FitModel> prepared =
      entries_.empty() || model_.is2d()
          ? nullptr
          : FitterInternals::fitModel(*entries_.front().prepared.fitter);
  Prepared made = make(camera, origin, warning, prepared);
  entries_.push_front({camera, made});
  if (entries_.size() > capacity_) entries_.pop_back();
  return made;
}

const std::string& FitterCache::cameraSource() const {
  return camera_.kind == CameraChoice::Kind::kFile ? camera_.file : model_path_;
}

Camera FitterCache::cameraFor(int width, int height, const std::string& input,
                              std::optional<double> stated_focal_px, CameraOrigin* origin,
                              std::string* warning) const {
  if (camera_.kind == CameraChoice::Kind::kFocal) {
    origin->source = "focal";
    return focalCamera(camera_.focal_px, width, height);
  }
  const bool file = camera_.kind == CameraChoice::Kind::kFile;
  const Camera& base = file ? camera_.file_camera : model_.camera;
  origin->source = file ? camera_.file : "model";
  if (width == base.width && height == base.height) return base;
  const std::string other_size = "'" + input + "' is " + sizeText(width, height) +
                                 " but the camera (" + cameraSource() + ") is " +
                                 sizeText(base.width, base.height);
  // Another size under the model's camera: a photograph of an unknown camera. What its file
  // states about its focal length beats any guess.
  if (!file && stated_focal_px && *stated_focal_px > 0 && std::isfinite(*stated_focal_px)) {
    origin->source = "exif";
    *warning = other_size + ": fitting with the focal length its EXIF data states (" +
               number(*stated_focal_px) + " px)";
    return focalCamera(*stated_focal_px, width, height);
  }
  if (sameAspectRatio(base, width, height)) {
    origin->source += ", rescaled";
    origin->rescaled = true;
    *warning = other_size + ": fitting with the camera rescaled by " +
               number(static_cast<double>(width) / base.width) + " (same aspect ratio)";
    return rescaledCamera(base, width, height);
  }
  if (file)
    throw Error(input, "the image is " + sizeText(width, height) + " but the camera (" +
                           cameraSource() + ") is " + sizeText(base.width, base.height) +
                           ", another aspect ratio: give this camera's calibration (--camera)");
  origin->source = "field of view";
  const double focal = defaultFocalPx(width, height);
  *warning = other_size + ", another aspect ratio, and its file states no focal length: fitting " +
             "with a pinhole of a " + number(kDefaultFieldOfViewDeg) +
             " degree field of view (focal " + number(focal) +
             " px; --focal or --camera give the real one)";
  return focalCamera(focal, width, height);
}

FitterCache::Prepared FitterCache::make(const Camera& camera, CameraOrigin origin,
                                        std::string warning,
                                        const std::shared_ptr<const FitModel>& prepared) const {
  Prepared p;
  p.made = true;
  p.camera_origin = std::move(origin);
  p.warning = std::move(warning);
  Model model;
  try {  // the model itself for its own camera
    model = model_.is2d() ? model_ : withCamera(model_, camera);
  } catch (const Error& e) {
    throw Error(cameraSource(), e.what());
  }
  std::shared_ptr<Fitter> fitter;
  try {
    fitter = prepared ? std::make_shared<Fitter>(FitterInternals::sharing(
                            prepared->forCamera(std::move(model)), params_))
                      : std::make_shared<Fitter>(std::move(model), params_);
  } catch (const Error& e) {
    throw Error(model_path_, e.what());
  }
  // The one-time precomputation here, so that the first fit's time is the fit's.
  fitter->precompute();
  p.fitter = std::move(fitter);
  return p;
}

}  // namespace aam25d
