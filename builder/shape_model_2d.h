#pragma once
// The standard 2D AAM's shape model (Matthews and Baker 2004, section 4.2), the baseline the
// paper compares against: Procrustes alignment of the annotated 2D shapes, the similarity basis
// of the mean, and a PCA of what remains, orthogonal to that basis.
#include <Eigen/Core>
#include <vector>

#include "builder/shape_pca.h"
#include "common/model.h"

namespace aam25d {

struct ShapeModel2dResult {
  ShapeModel2D pdm;
  double variance_kept = 0;  // of the aligned shapes' variance outside the similarity span
};

// `shapes` hold the image positions of every landmark of each training image. The mean keeps
// the training shapes' mean centroid size, in pixels. Throws Error for fewer than two shapes
// or shapes of different sizes.
ShapeModel2dResult buildShapeModel2d(const std::vector<std::vector<Eigen::Vector2d>>& shapes,
                                     const ShapePcaOptions& options = {});

}  // namespace aam25d
