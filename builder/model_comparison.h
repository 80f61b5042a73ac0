#pragma once
// How close a recovered shape model is to a known one (synthetic ground truth): the mean shape
// after similarity alignment, and the principal angles between the deformation subspaces.
#include <vector>

#include "common/model.h"

namespace aam25d {

struct ShapeModelComparison {
  double mean_rms_mm = 0;                    // per-landmark RMS distance after similarity alignment
  std::vector<double> principal_angles_deg;  // ascending; size = compared modes
};

// true_mean: 3v shape vector; true_modes: 3v x k deformation modes (any frame; they are rotated
// into the recovered model's frame and the similarity directions are projected out, since GPA
// removes those). Gives the principal angles between the span of the first min(k, n) recovered
// modes and the span of all k true modes (the true modes' order by variance need not survive
// the restriction to landmarks and the similarity projection).
ShapeModelComparison compareShapeModels(const ShapeModel& recovered,
                                        const Eigen::VectorXd& true_mean,
                                        const Eigen::MatrixXd& true_modes);

}  // namespace aam25d
