#pragma once
// Training textures from monocular annotated images: the 3D PDM is fitted to each image's 2D
// landmarks (shape, 6-DOF pose, shape prior), and the fitted mesh's projection warps the image.
// The fits are the ground truth that the fitting experiments perturb (paper eqs. 48-49).
#include <string>
#include <vector>

#include "builder/pdm_landmark_fit.h"
#include "builder/training_textures.h"
#include "common/model.h"

namespace aam25d {

struct MonocularFit {
  std::string image;
  std::string landmarks;  // the landmark file fitted
  PdmFit fit;
};

// Fits every image (its landmark file beside it, same stem) with the model's PDM and camera.
// Images of another size than the model's camera, or whose landmark count differs, are errors
// naming the file; images without a landmark file are skipped and named in `warnings`.
std::vector<MonocularFit> fitMonocularImages(const Model& model,
                                             const std::vector<std::string>& images,
                                             const PdmFitOptions& options,
                                             std::vector<std::string>* warnings);

std::vector<TextureSample> monocularTextureSamples(const Model& model,
                                                   const std::vector<MonocularFit>& fits);

}  // namespace aam25d
