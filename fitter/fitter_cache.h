#pragma once
// Prepared fitters per image size, for a front end that meets images of several sizes (a folder
// of photographs, a video after a folder): each size needs the model re-derived for its camera
// (fitter/camera_rescale.h) and the fitter's one-time precomputation. The cache keeps the most
// recently used sizes only, so a folder of photographs of a thousand sizes holds at most
// `capacity` prepared fitters at a time, not a thousand: each one a copy of the model for its
// camera, with the precomputations that depend on the frame alone shared by all of them
// (FitModel::forCamera).
#include <list>
#include <memory>
#include <optional>
#include <string>

#include "common/camera.h"
#include "common/model.h"
#include "fitter/fitter.h"
#include "fitter/types.h"

namespace aam25d {

// The camera the fits go through: the model's own (default), a calibrated camera (aam25d-fit
// --camera FILE), or a pinhole of a given focal length for photographs nobody calibrated
// (--focal F: principal point at the image centre, no distortion). Under the model's own, an
// image of another size is a photograph of an unknown camera: see FitterCache::get.
struct CameraChoice {
  enum class Kind { kModel, kFile, kFocal } kind = Kind::kModel;
  Camera file_camera;   // kFile
  std::string file;     // kFile: the file it came from, for messages and records
  double focal_px = 0;  // kFocal
};

// --focal F for width x height images.
Camera focalCamera(double focal_px, int width, int height);

// The field of view assumed for a photograph of an unknown camera whose file states no focal
// length, across its longer side: a typical webcam's or phone's main camera (60-70 degrees).
inline constexpr double kDefaultFieldOfViewDeg = 60.0;
// The focal length, pixels, of that field of view for a width x height image.
double defaultFocalPx(int width, int height);

// Where a fitter's camera comes from.
struct CameraOrigin {
  // "model", the --camera file, "focal", "exif" (the file's focal length), "field of view"
  // (kDefaultFieldOfViewDeg); + ", rescaled"; "" for 2D
  std::string source;
  bool rescaled = false;  // the model's or the file's camera rescaled to the image size
};

class FitterCache {
 public:
  // Most front ends alternate between a few sizes (a folder of one camera, a video and its
  // stills); four keeps those warm.
  static constexpr size_t kDefaultCapacity = 4;

  // Prepares the fitter of the camera's own size now, so that a model or camera that cannot be
  // fitted fails before any output (Error naming `model_path` or the camera file).
  FitterCache(const Model& model, const Params& params, const std::string& model_path,
              CameraChoice camera = {}, size_t capacity = kDefaultCapacity);

  struct Prepared {
    std::shared_ptr<const Fitter> fitter;  // stays valid after the cache lets it go
    CameraOrigin camera_origin;
    bool made = false;    // this call prepared it
    std::string warning;  // made with a rescaled camera: what a front end tells its user
  };
  // The precomputed fitter for images of this size. Under the model's camera: the model's own
  // size gets it; another size is a photograph of an unknown camera, which gets a pinhole of
  // `stated_focal_px` where the file states one (its EXIF data), else the model's camera
  // rescaled where the aspect ratio is the same, else a pinhole of the default field of view;
  // never an Error. Under --camera, another size of the same aspect ratio gets that camera
  // rescaled and another aspect ratio is an Error naming `input` (the calibration is not this
  // camera's). --focal: that pinhole at every size. A 2D AAM has no camera: one fitter for
  // every size. Evicts the least recently used camera beyond the capacity.
  Prepared get(int width, int height, const std::string& input,
               std::optional<double> stated_focal_px = std::nullopt);

  size_t size() const { return entries_.size(); }
  size_t capacity() const { return capacity_; }

 private:
  struct Entry {
    Camera camera;
    Prepared prepared;
  };
  // The camera for images of this size, where it comes from, and the warning of an assumed one.
  Camera cameraFor(int width, int height, const std::string& input,
                   std::optional<double> stated_focal_px, CameraOrigin* origin,
                   std::string* warning) const;
  // The file the camera comes from (--camera), else the model's: what messages name.
  const std::string& cameraSource() const;
  // `prepared`: a cached fitter's data, whose precomputation the new camera's shares (null: a
  // fresh one).
  Prepared make(const Camera& camera, CameraOrigin origin, std::string warning,
                const std::shared_ptr<const FitModel>& prepared) const;

  const Model& model_;
  Params params_;
  std::string model_path_;
  CameraChoice camera_;
  size_t capacity_;
  std::list<Entry> entries_;  // the most recently used first; a handful, so a list suffices
};

}  // namespace aam25d
