#pragma once
// What aam25d-fit reads and writes for one fitted image or video frame: the input image, the
// JSON record, the landmarks as an iBUG .pts set, and the overlay picture (the input with the
// projected mesh, plus the fitted 3D mesh from the front, the side and above, as in the paper's
// figure 4). Kept out of the fitting library: it is the tool's presentation, and it may use
// datasets/.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "common/landmarks.h"
#include "common/model.h"
#include "fitter/fitter.h"

namespace aam25d {

struct FitRecord {
  std::string image;  // the input file (for a video frame: the video)
  int frame = -1;     // video frame index; -1 for an image
  double frame_time_s = -1;
  std::string init;                   // "detector", "landmarks" or "tracked"
  std::optional<cv::Rect> detection;  // the detector box the fit started from
  std::string detector;               // the detector that gave it ("haar", "dlib")
  int starts_tried = 1;               // the automatic starts the fit chose from (fitBest)
  bool redetected = false;            // video: the tracker restarted from a new detection
  bool lost = false;         // video: no usable fit in this frame, so the next one is re-detected
  bool shape_refit = false;  // video: fitted again with the prior (TrackedFrame::refitted)
  cv::Size image_size;
  bool camera_rescaled = false;  // the camera was rescaled to the image size
  Camera camera;                 // the camera the fit went through
  std::string camera_source;     // "model", a calibration file, "focal" (+ ", rescaled"); "": 2D
  double time_ms = 0;            // initial estimate + fit
  FitResult fit;
};

// The record as JSON: image, algorithm, status, message, iterations, error, cost, landmarks,
// shape_camera_mm (v x 3), pose {R, t_mm, yaw_deg, pitch_deg, roll_deg}, p, lambda, init,
// detection_box, time_ms, ... A no-face record has empty landmarks/shape and a null pose.
nlohmann::json fitRecordJson(const FitRecord& record);
// The inverse of fitRecordJson for a record the tool wrote (a video's frames, read back to
// resume it): everything but the camera, which the caller knows. Numbers round-trip exactly
// (nlohmann writes the shortest decimal that reads back as the same double), so a tracker
// restarted from a record starts where the record's fit ended. Throws Error (no file name: the
// caller's) on a missing field or a wrong type.
FitRecord fitRecordFromJson(const nlohmann::json& json);
// The record's camera: {"K" (3x3 rows), "distortion", "size" [w, h], "source"}; null for a 2D
// model's fit (no camera).
nlohmann::json cameraJson(const FitRecord& record);

// The fitted landmarks as a landmark set of the model's scheme.
Landmarks2D fitLandmarks(const Model& model, const FitResult& fit);

// The overlay: `image` with the projected triangles and landmarks, and beside it a 2 x 2 grid of
// square panels as high as the image (each half of it): the 3D mesh in the camera frame from
// the front, the side and above (orthographic, one scale), and the fit's numbers. CV_8UC3 of
// (image.cols + image.rows rounded up to even) x (image.rows rounded up to even).
cv::Mat drawFitOverlay(const cv::Mat& image, const Model& model, const FitRecord& record);

// Creates the output folder `dir` (and its parents) or checks the one there: a folder, writable.
// Throws Error naming it.
void prepareOutputFolder(const std::string& dir);

// Atomic writers (temporary file + rename); throw Error naming `path`.
void writeJsonFile(const std::string& path, const nlohmann::json& json);
void writeImageFile(const std::string& path, const cv::Mat& image);

}  // namespace aam25d
