#pragma once
// Generalised Procrustes Analysis of 3D shapes: location, rotation and scale removed.
#include <vector>

#include "common/camera.h"
#include "common/shape.h"

namespace aam25d {

struct GpaResult {
  Points3 mean;                  // centred, at the training set's mean centroid size (mm)
  std::vector<Points3> aligned;  // each shape in the mean's frame, at the mean's size
  // Per shape: shape_i ~= scale_i * pose_i(aligned_i), i.e. pose_i maps the mean frame into the
  // shape's original (camera) frame once the scale is applied.
  std::vector<RigidTransform> poses;
  std::vector<double> scales;
  int iterations = 0;
};

struct GpaOptions {
  int max_iterations = 100;
  double tolerance = 1e-10;  // change of the mean (relative, squared norm) that stops the loop
};

GpaResult generalisedProcrustes(const std::vector<Points3>& shapes, const GpaOptions& options = {});

// Nearest rotation (Frobenius) to a 3x3 matrix, e.g. a sum of rotations (chordal mean).
Eigen::Matrix3d nearestRotation(const Eigen::Matrix3d& M);

// Rotation R minimising |R * source - target| over centred point sets (Kabsch, no reflection).
Eigen::Matrix3d optimalRotation(const Points3& source, const Points3& target);

// Similarity alignment of `source` onto `target` (Umeyama), returns the aligned source.
Points3 alignSimilarity(const Points3& source, const Points3& target);

}  // namespace aam25d
