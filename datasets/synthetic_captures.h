#pragma once
// Synthetic multi-camera captures with exact ground truth: chessboard views for calibration and
// faces drawn from a known 3D shape model, as image folders laid out like real captures.
//
//   out_dir/calib/cam1/board_000.png ...   (the trailing number pairs frames across cameras)
//   out_dir/faces/cam1/face_000.png + face_000.pts (iBUG 68, with landmark noise) ...
//   out_dir/texture.png                    (the face texture in UV space)
//   out_dir/truth.json                     (everything in SyntheticCaptureTruth)
#include <Eigen/Core>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/landmarks.h"
#include "common/rig.h"
#include "datasets/obj_mesh.h"
#include "datasets/synthetic_face.h"

namespace aam25d {

struct SyntheticCaptureParams {
  int num_cameras = 2;  // 2 or 3, side by side, camera 1 on the left
  int num_faces = 20;
  int num_board_views = 12;
  // false: the board views are drawn (truth.json lists them, the faces stay the same) but their
  // images are not rendered, for builds against the exact rig (rig_truth.yml); rendering the
  // supersampled chessboards is most of the time otherwise.
  bool board_images = true;
  double landmark_noise_px = 0.5;  // Gaussian noise of the .pts files (truth stays exact)
  unsigned seed = 1;
  int image_width = 1024;
  int image_height = 768;
  double focal_px = 1200.0;             // each camera jitters it by about 1%
  double distortion = 1.0;              // scales the mild default lens distortion; 0 = pinhole
  double baseline_mm = 200.0;           // between neighbouring cameras
  double face_distance_mm = 600.0;      // the cameras verge on a point this far in front
  double max_head_rotation_deg = 15.0;  // per axis (yaw, pitch, roll), uniform
  double face_jitter_mm = 20.0;         // head position, per axis
  int num_shape_modes = 4;
  cv::Size board_inner_corners = cv::Size(9, 6);
  double board_square_mm = 25.0;
  double pixel_noise = 2.0;  // Gaussian image noise, grey levels
  double shading = 0.3;      // Lambert share of the face shading (light at each camera)
  int texture_size = 512;    // of the procedural texture, when none is given
};

struct SyntheticBoardView {
  std::string name;     // "board_007"
  RigidTransform pose;  // board frame -> camera 1
  // Per camera, exact, in chessboardCornerPoints order.
  std::vector<std::vector<Eigen::Vector2d>> corners;
};

struct SyntheticFace {
  std::string name;                                       // "face_003"
  Eigen::VectorXd params;                                 // shape parameters b
  Eigen::VectorXd shape;                                  // mean + modes * b, face frame, mm
  RigidTransform head_pose;                               // face frame -> camera 1
  Points3 landmarks3d;                                    // 68 landmarks in the camera-1 frame, mm
  std::vector<std::vector<Eigen::Vector2d>> landmarks2d;  // per camera, exact projections
  std::vector<Landmarks2D> noisy;                         // per camera, what the .pts files hold
  std::vector<std::vector<bool>> visible;                 // per camera and landmark (ray cast)
};

struct SyntheticCaptureTruth {
  SyntheticCaptureParams params;
  Rig rig;                                // exact cameras and poses (rms 0)
  std::vector<std::string> camera_names;  // "cam1", "cam2"[, "cam3"]
  SyntheticFaceModel model;
  std::vector<int> landmark_vertices;  // ibug68LandmarkVertices()
  std::vector<SyntheticBoardView> boards;
  std::vector<SyntheticFace> faces;
};

// The rig of `params`: cameras on a horizontal line, verged on the face point, camera 1 the
// reference; intrinsics and distortion slightly different per camera, deterministic in the seed.
Rig makeSyntheticRig(const SyntheticCaptureParams& params);

// Writes the captures described above into out_dir (created if needed; existing files with the
// same names are replaced). `mesh` is in the face frame (loadCanonicalFaceMesh); an empty
// `texture` means makeProceduralFaceTexture. Every file is written atomically. `progress`, when
// set, is called after each image with (done, total). Throws Error on bad parameters or I/O.
SyntheticCaptureTruth generateSyntheticCaptures(
    const std::string& out_dir, const SyntheticCaptureParams& params, const TexturedMesh& mesh,
    const cv::Mat& texture = cv::Mat(),
    const std::function<void(int done, int total)>& progress = {});

// Reads truth.json back (everything but the noisy landmarks' `source`, which names the .pts file).
SyntheticCaptureTruth readSyntheticCaptureTruth(const std::string& path);

}  // namespace aam25d
