#pragma once
// The appearance half of a model: base mesh layout, training textures, texture PCA with the
// gain and offset images (paper sections 2.3-2.4).
#include <vector>

#include "builder/texture_pca.h"
#include "builder/training_textures.h"
#include "common/model.h"

namespace aam25d {

// A coarse level of the coarse-to-fine fit (Model::coarse_levels).
struct CoarseLevelOptions {
  int target_pixels = 0;      // about this many texture frame pixels
  double shape_variance = 1;  // keep the fewest shape modes that reach this share of the
                              // variance of the model's modes, in (0, 1]
};

// Coarse levels of about `pixels` texture frame pixels each, coarsest first, level i of L
// keeping 1 - 0.2 (L - i) / L of the shape variance (80 and 90 % for two levels).
std::vector<CoarseLevelOptions> coarseLevelsOf(const std::vector<int>& pixels);

// The finest texture frame's default size for a feature type: 25,000 pixels, and 6,000 for
// dense SIFT, whose channels are pooled over a Gaussian of 2 image pixels and so hold no detail
// a frame of a quarter of the pixels (half the resolution per side) misses. Measured on IMM
// (5 folds of 6 unseen persons, ESFA; docs/results.md, experiment 7): 75.0 % within 7.5 px at
// 5,900 pixels against 73.3 % at 25,000, at 3.5 times less per iteration.
int defaultTargetPixels(FeatureType features);

struct AppearanceOptions {
  int mesh_width = 0;     // texture frame width in pixels; 0: about target_pixels pixels
  int target_pixels = 0;  // 0: defaultTargetPixels(features)
  // The band outside the mesh outline every level's frame holds, as a fraction of the mean
  // shape's width (layoutBaseMesh); its pixels count towards target_pixels. Without it the jaw
  // points see skin on one side only. It helps where the background behind the contour looks
  // alike in every image and, fitted with one variance for every sample, hurts where it does
  // not; the fitter's per-sample noise (fitter/types.h PixelNoise, the default) weighs the band
  // by its training residuals, so a background that varies counts little (docs/results/
  // exp7-unseen.md): IMM's unseen persons 72.8 -> 76.7 % within 7.5 px at 0.05, the demo's renders
  // over random backgrounds 100 % within 2 px either way. A 2D AAM holds no residual scales to
  // weigh it by: aam25d-build --2d leaves it out unless asked (Aam2dOptions).
  double band = 0.05;
  // What the appearance describes (common/features.h): Model::features, for every level.
  FeatureType features = FeatureType::kGrey;
  TexturePcaOptions pca;
  // The levels below the finest, coarsest first: about a tenth and a third of the finest
  // level's pixels (each level about 1.8 times finer per side than the one below), with the
  // shape modes that keep 80 and 90 % of the variance the model's modes keep: the coarse levels
  // find the pose and the large modes, the finest refines. A level with more than 70 % of the
  // pixels of the level above it is left out. Empty: a one-level model.
  std::vector<CoarseLevelOptions> coarse_levels = coarseLevelsOf({2500, 8000});
  // Where every level's textures are warped and its PCA passes run (builder/
  // training_textures.h); empty: here.
  WarpedTextureBlocksFactory texture_blocks;
};

struct AppearanceReport {
  int textures = 0;
  int outside_samples = 0;  // textures whose mesh left the image somewhere
};

// Lays out the base mesh from the model's shape part (s0 projected through the base pose), warps
// the samples and fills model.base_mesh and model.appearance, then the coarse levels the same
// way from the smoothed images (model.coarse_levels). Shows progress on a terminal.
AppearanceReport addAppearance(Model& model, std::vector<TextureSample> samples,
                               const AppearanceOptions& options = {});

}  // namespace aam25d
