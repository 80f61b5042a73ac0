#pragma once
// `aam25d-build --2d`: a standard 2D AAM (Matthews and Baker 2004) from annotated images, the
// baseline of the paper's evaluation, written in the same model file format (pdm2d records).
#include <map>
#include <string>
#include <vector>

#include "builder/appearance_builder.h"
#include "builder/shape_pca.h"
#include "common/model.h"

namespace aam25d {

// A 2D AAM's appearance defaults: those of a 2.5D model without the outline band, which only
// a fit weighing samples by their training residuals copes with over varying backgrounds, and a
// 2D AAM holds no such residuals (SIC 2D and PO 2D on the fitter tests' renders over random
// backgrounds fail with it).
inline AppearanceOptions aam2dAppearanceDefaults() {
  AppearanceOptions options;
  options.band = 0;
  return options;
}

struct Aam2dOptions {
  ShapePcaOptions pca;
  AppearanceOptions appearance = aam2dAppearanceDefaults();
  // The fewest annotated images the build accepts (--nrsfm needs more than the 2D AAM's 2),
  // checked before the appearance model is built; `why` says what needs them.
  int min_images = 2;
  std::string min_images_why = "a 2D AAM";
};

struct Aam2dReport {
  int images = 0;
  std::vector<std::string> warnings;  // images skipped (no landmark file)
  AppearanceReport texture;
  std::map<std::string, int> detections;             // per detector, images where it found the face
  std::vector<std::vector<Eigen::Vector2d>> shapes;  // the training landmarks, one set per image
};

// Every image in `dirs` with a landmark file beside it (same stem); images may differ in size
// (the model records the first one's). Throws Error naming the file for unreadable images or
// landmark files, or landmark counts that differ from the first image's.
Model build2dModel(const std::vector<std::string>& dirs, const Aam2dOptions& options,
                   Aam2dReport* report);

}  // namespace aam25d
