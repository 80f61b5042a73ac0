#pragma once
// What a model file holds, as JSON: aam25d-inspect --json prints it, the Python module's
// Model.inspect() returns it.
#include <nlohmann/json.hpp>

#include "common/model.h"

namespace aam25d {

// format_version, kind, tool_version, created, landmark_scheme, landmarks, training_shapes,
// shape_modes, shape_variance_kept, the shape variances and mean shape (mm, or px for a 2D
// AAM), camera and base pose (2.5D), triangles, appearance_modes, pixels,
// appearance_variance_kept, texture_frame, levels, box_relations, ibug68_shared.
nlohmann::json modelSummaryJson(const Model& model);

}  // namespace aam25d
