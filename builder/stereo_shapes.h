#pragma once
// From stereo (or multi-camera) folders of annotated images to metric 3D landmark shapes in the
// frame of camera 1: pairing frames, reading landmarks, triangulating, dropping outlier frames.
#include <string>
#include <vector>

#include "builder/contour_landmarks.h"
#include "calib/triangulation.h"
#include "common/rig.h"
#include "common/shape.h"

namespace aam25d {

struct StereoShapeOptions {
  int expected_landmarks = -1;        // -1: take the count of the first landmark file
  bool allow_partial_frames = false;  // keep frames seen by >= 2 cameras when folders differ
  // A frame is dropped when its RMS exceeds max(outlier_factor * median frame RMS,
  // outlier_floor_px).
  double outlier_factor = 3.0;
  double outlier_floor_px = 2.0;
  // Contour landmarks (builder/contour_landmarks.h): a view slides when it disagrees with the
  // reference view by more than max(floor, factor * the frame's RMS on the fixed landmarks).
  double contour_slide_factor = 3.0;
  double contour_slide_floor_px = 2.0;
  TriangulationOptions triangulation;
};

struct TriangulatedFrame {
  std::string name;                  // first image of the frame, for messages
  std::vector<std::string> images;   // per camera, "" where the camera has no annotated view
  Points3 points;                    // camera-1 frame, mm
  std::vector<double> point_rms_px;  // per landmark, over the observations used
  std::vector<int> point_views;      // observations used per landmark
  int slid_observations = 0;         // contour observations not used (slid along the silhouette)
  int reference_camera = -1;         // most frontal camera (contour handling), -1 if none
  std::vector<std::vector<double>> view_errors_px;  // [landmark][camera], NaN where unseen
  double rms_px = 0;                                // over all observations of the frame
  int views = 0;                                    // cameras with a landmark file for this frame
};

struct StereoShapeReport {
  std::vector<TriangulatedFrame> kept;
  std::vector<TriangulatedFrame> dropped;
  std::vector<std::string> warnings;
  std::string scheme;
  int landmark_count = 0;
};

// sessions[k] lists one folder per rig camera (same order as the calibration).
StereoShapeReport triangulateSessions(const Rig& rig,
                                      const std::vector<std::vector<std::string>>& sessions,
                                      const StereoShapeOptions& options = {});

// Reprojection RMS over the observations used, for the selected landmarks.
double reprojectionRms(const std::vector<TriangulatedFrame>& frames,
                       const std::vector<bool>& select);

// Reprojection RMS over every observation, slid contour observations included.
double allObservationsRms(const std::vector<TriangulatedFrame>& frames,
                          const std::vector<bool>& select);

// What aam25d-build reports of a triangulation: the reprojection RMS over all points, the inner
// face and the contour (the used observations, and every one, slid contour ones included), the
// slid observations, and per landmark its RMS over the frames, the worst first.
struct StereoStatistics {
  double rms_all_px = 0, rms_inner_px = 0, rms_contour_px = 0;
  double rms_all_observations_px = 0, rms_contour_all_observations_px = 0;
  int slid_observations = 0, observations = 0;
  std::vector<double> landmark_rms_px;  // per landmark
  std::vector<int> worst_landmarks;     // the landmarks by their RMS, the worst first
};
StereoStatistics stereoStatistics(const StereoShapeReport& report);

}  // namespace aam25d
