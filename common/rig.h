#pragma once
// A calibrated multi-camera rig (in common/: calib computes it, datasets renders through it).
// Camera 1 (index 0) is the reference: poses[i] maps points from camera 1's frame to camera i's
// frame (x_i = R_i x_1 + t_i, t in millimetres); poses[0] = identity.
#include <vector>

#include "common/camera.h"

namespace aam25d {

struct Rig {
  std::vector<Camera> cameras;
  std::vector<RigidTransform> poses;
  double rms = 0.0;                // overall reprojection RMS, pixels
  std::vector<double> camera_rms;  // per camera, pixels
  size_t size() const { return cameras.size(); }
};

}  // namespace aam25d
