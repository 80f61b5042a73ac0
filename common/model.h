#pragma once
// What a model file holds: a description of the face, never any fit state.
#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/record_file.h"

namespace aam25d {

// The metric 3D point distribution model, s = s0 + Phi p (paper eq. 1 without pose terms).
struct ShapeModel {
  Eigen::VectorXd s0;         // mean shape (X1..Xv, Y1..Yv, Z1..Zv), mm, in the PDM frame
  Eigen::MatrixXd phi;        // 3v x n orthonormal modes
  Eigen::VectorXd variances;  // n mode variances, mm^2
  int vertexCount() const { return static_cast<int>(s0.size() / 3); }
  int modeCount() const { return static_cast<int>(phi.cols()); }
};

struct Model {
  std::string tool_version;
  std::string created;          // ISO 8601, UTC
  std::string landmark_scheme;  // e.g. "ibug68"
  int landmark_count = 0;
  int training_shapes = 0;
  double shape_variance_kept = 0;  // fraction of the training variance the modes keep
  Camera camera;                   // the camera the model projects into (eq. 8)
  RigidTransform base_pose;        // R0, t0: PDM frame -> camera frame
  ShapeModel pdm;
  std::vector<Eigen::Vector3i> triangles;  // Delaunay of the projected mean shape s0p
  // Records this version does not interpret (written by a newer minor version); kept so that
  // re-saving a model does not lose them.
  std::map<std::string, Record> extra_records;
};

}  // namespace aam25d
