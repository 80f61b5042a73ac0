#pragma once
// PCA of aligned 3D shapes: s = s0 + Phi p, keeping a variance fraction or at most N modes.
#include <vector>

#include "common/model.h"
#include "common/shape.h"

namespace aam25d {

struct ShapePcaOptions {
  double variance_fraction = 0.95;  // keep the fewest modes that reach this fraction
  int max_modes = -1;               // -1: no limit
};

struct ShapePcaResult {
  ShapeModel model;
  double variance_kept = 0;  // fraction actually kept
  double total_variance = 0;
};

// `aligned` are GPA-aligned shapes; the PCA mean becomes s0.
ShapePcaResult shapePca(const std::vector<Points3>& aligned, const ShapePcaOptions& options = {});

}  // namespace aam25d
