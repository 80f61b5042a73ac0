#include "fitter/fitter_cache.h"

#include <algorithm>
#include <cstdio>
#include <utility>

#include "common/error.h"
#include "fitter/camera_rescale.h"

namespace aam25d {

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

FitterCache::Prepared FitterCache::get(int width, int height, const std::string& input) {
  if (model_.is2d()) {  // a 2D AAM has no camera: one fitter for every image size
    width = model_.camera.width;
    height = model_.camera.height;
  }
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (it->width != width || it->height != height) continue;
    entries_.splice(entries_.begin(), entries_, it);  // now the most recently used
    Prepared found = entries_.front().prepared;
    found.made = false;
    found.warning.clear();
    return found;
  }
  Prepared made = make(width, height, input);
  entries_.push_front({width, height, made});
  if (entries_.size() > capacity_) entries_.pop_back();
  return made;
}

const std::string& FitterCache::cameraSource() const {
  return camera_.kind == CameraChoice::Kind::kFile ? camera_.file : model_path_;
}

Camera FitterCache::cameraFor(int width, int height, const std::string& input, CameraOrigin* origin,
                              std::string* warning) const {
  if (camera_.kind == CameraChoice::Kind::kFocal) {
    origin->source = "focal";
    return focalCamera(camera_.focal_px, width, height);
  }
  const bool file = camera_.kind == CameraChoice::Kind::kFile;
  const Camera& base = file ? camera_.file_camera : model_.camera;
  origin->source = file ? camera_.file : "model";
  if (width == base.width && height == base.height) return base;
  if (!sameAspectRatio(base, width, height))
    throw Error(input, "the image is " + sizeText(width, height) + " but the camera (" +
                           cameraSource() + ") is " + sizeText(base.width, base.height) +
                           ", another aspect ratio: give this camera's calibration (--camera)");
  origin->source += ", rescaled";
  origin->rescaled = true;
  char ratio[32];
  std::snprintf(ratio, sizeof ratio, "%.4g", static_cast<double>(width) / base.width);
  *warning = "'" + input + "' is " + sizeText(width, height) + " but the camera (" +
             cameraSource() + ") is " + sizeText(base.width, base.height) +
             ": fitting with the camera rescaled by " + ratio + " (same aspect ratio)";
  return rescaledCamera(base, width, height);
}

FitterCache::Prepared FitterCache::make(int width, int height, const std::string& input) const {
  Prepared p;
  p.made = true;
  Model model = model_;
  if (!model_.is2d()) {
    const Camera camera = cameraFor(width, height, input, &p.camera_origin, &p.warning);
    try {
      model = withCamera(model_, camera);  // the model itself for its own camera
    } catch (const Error& e) {
      throw Error(cameraSource(), e.what());
    }
  }
  std::shared_ptr<Fitter> fitter;
  try {
    fitter = std::make_shared<Fitter>(std::move(model), params_);
  } catch (const Error& e) {
    throw Error(model_path_, e.what());
  }
  // The one-time precomputation here, so that the first fit's time is the fit's.
  fitter->precompute();
  p.fitter = std::move(fitter);
  return p;
}

}  // namespace aam25d
