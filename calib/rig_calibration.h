#pragma once
// Chessboard calibration of a multi-camera rig: per-camera intrinsics (OpenCV's 5-coefficient
// distortion model), each camera's pose relative to camera 1 (stereo calibration), then a joint
// bundle adjustment of every intrinsic, distortion, relative pose and board pose.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calib/chessboard.h"
#include "common/rig.h"

namespace aam25d {

struct CalibrationParams {
  cv::Size board{9, 6};       // inner corners (columns, rows)
  double square_mm = 25;      // square side; the rig's translations come out in this unit
  bool fix_aspect = false;    // keep fx / fy = 1
  bool fix_k3 = false;        // k3 = 0 (advisable with few or frontal views)
  bool zero_tangent = false;  // p1 = p2 = 0
  bool joint_refinement = true;
  int min_views = 3;  // frames with the board seen by both camera 1 and camera c
  ChessboardDetectParams detect;
};

// A frame (or one camera's image of it) left out of the calibration, and why.
struct SkippedView {
  size_t frame = 0;                // index into the frames given
  int camera = -1;                 // 0-based; -1 when the whole frame was dropped
  std::vector<std::string> files;  // the images concerned
  std::string reason;
};

struct CalibrationReport {
  double rms = 0;                             // overall, pixels (final stage)
  std::vector<double> camera_rms;             // per camera, pixels (final stage)
  std::vector<std::vector<double>> view_rms;  // [camera][frame], pixels; NaN = not used
  std::vector<double> mono_rms;               // per camera, single-camera calibration
  std::vector<double> stereo_rms;             // per camera c > 0, stereo calibration with 1
  std::vector<int> mono_views;                // frames used per camera
  std::vector<int> stereo_views;              // frames shared with camera 1, per camera
  std::vector<double> baselines_mm;           // |t| of camera c from camera 1 (0 for camera 1)
  bool refined = false;                       // joint refinement ran and was kept
  std::vector<SkippedView> skipped;
  std::vector<std::string> warnings;
};

// corners[f][c]: camera c's board corners in frame f; empty when there is no image or no board.
struct BoardDetections {
  std::vector<std::vector<std::vector<cv::Point2f>>> corners;
  std::vector<cv::Size> image_sizes;  // per camera
};

// Detects the board in every image: frames[f][c] is camera c's image of frame f ("" when that
// camera has no image of the frame). Unreadable images and frames without a board are recorded
// in `report`; throws Error naming the files when no image can be read, images of one camera
// differ in size, or the board is found nowhere.
BoardDetections detectBoards(const std::vector<std::vector<std::string>>& frames,
                             const CalibrationParams& params, CalibrationReport* report = nullptr);

// Calibrates from detected corners. `camera_labels` (e.g. folders) name the cameras in errors;
// throws Error naming the camera when it has fewer than params.min_views usable frames.
Rig calibrateRigFromDetections(const BoardDetections& detections, const CalibrationParams& params,
                               const std::vector<std::string>& camera_labels,
                               CalibrationReport* report = nullptr,
                               const std::vector<std::vector<std::string>>* frames = nullptr);

// detectBoards + calibrateRigFromDetections; cameras are labelled by their images' folders.
Rig calibrateRig(const std::vector<std::vector<std::string>>& frames,
                 const CalibrationParams& params = CalibrationParams(),
                 CalibrationReport* report = nullptr);

}  // namespace aam25d
