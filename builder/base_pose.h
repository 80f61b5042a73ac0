#pragma once
// The PDM frame and the base pose R0, t0 (eq. 8) from the training shapes' poses.
#include "builder/gpa.h"

namespace aam25d {

struct PdmFrame {
  // Rotation from the GPA mean's frame into the face-aligned PDM frame: z along the face's
  // depth (its smallest principal axis, pointing away from the camera), x along the camera's
  // mean x axis projected onto the face plane, y = z cross x (down).
  Eigen::Matrix3d from_gpa = Eigen::Matrix3d::Identity();
  RigidTransform base_pose;  // PDM frame -> camera-1 frame: the mean training pose
};

PdmFrame estimatePdmFrame(const GpaResult& gpa);

}  // namespace aam25d
