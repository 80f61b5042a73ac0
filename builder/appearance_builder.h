#pragma once
// The appearance half of a model: base mesh layout, training textures, texture PCA with the
// gain and offset images (paper sections 2.3-2.4).
#include <vector>

#include "builder/texture_pca.h"
#include "builder/training_textures.h"
#include "common/model.h"

namespace aam25d {

struct AppearanceOptions {
  int mesh_width = 0;  // texture frame width in pixels; 0: about target_pixels pixels
  int target_pixels = 25000;
  TexturePcaOptions pca;
};

struct AppearanceReport {
  int textures = 0;
  int outside_samples = 0;  // textures whose mesh left the image somewhere
};

// Lays out the base mesh from the model's shape part (s0 projected through the base pose), warps
// the samples and fills model.base_mesh and model.appearance. Shows progress on a terminal.
AppearanceReport addAppearance(Model& model, std::vector<TextureSample> samples,
                               const AppearanceOptions& options = {});

}  // namespace aam25d
