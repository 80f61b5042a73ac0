#pragma once
// Coarse-to-fine levels (Model::coarse_levels): what one level of a model is, and the image a
// level samples. The builder learns each level's appearance from training images prepared by
// levelImage and the fitter fits images prepared the same way, so the two cannot disagree.
#include <opencv2/core.hpp>
#include <string>

#include "common/model.h"

namespace aam25d {

// The number of levels: the coarse levels and the finest.
inline int levelCount(const Model& model) {
  return static_cast<int>(model.coarse_levels.size()) + 1;
}

// Every member of `model` but its textures (the finest appearance and the coarse levels). A
// level's model replaces them: copying them first copied tens of megabytes per level, for every
// camera a photograph of a new size prepares.
Model untexturedCopy(const Model& model);

// The model as level `level` sees it (0 = coarsest, levelCount - 1 = the finest): that level's
// base mesh and appearance, the shape model cut to the level's first modes, no coarse levels.
Model levelModel(const Model& model, int level);

// "level 1 of 3: 2484 pixels in a 61x61 frame, images smoothed by 1.71 px, 7 shape and 42
// appearance modes": coarse level i (0 = coarsest) as the tools print it.
std::string coarseLevelSummary(const Model& model, size_t i);

// The Gaussian sigma (camera pixels) that keeps from the image only what a texture frame of
// `frame_scale` frame pixels per camera pixel can sample without aliasing: the frame's pixel
// spacing is 1 / frame_scale camera pixels, and a Gaussian of half a sample spacing removes most
// of what lies above its Nyquist frequency, minus the half pixel the image already has.
// 0 when the frame is at least as fine as the image.
double levelImageBlur(double frame_scale);

// The image a level samples: the float grey image `grey` smoothed by a Gaussian of `sigma`
// camera pixels (borders replicated); `grey` itself at sigma 0.
cv::Mat levelImage(const cv::Mat& grey, double sigma);

}  // namespace aam25d
