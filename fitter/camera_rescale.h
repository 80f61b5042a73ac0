#pragma once
// A model for images of another size taken with the same camera (e.g. a video recorded at half
// the resolution of the calibration images): the intrinsics scale with the image, the metric
// shape, the base pose, the distortion and the appearance stay as they are.
#include "common/model.h"

namespace aam25d {

// Relative difference of the two sizes' aspect ratios beyond which withCameraSize refuses.
inline constexpr double kMaxAspectMismatch = 0.01;

// True when width x height has the model camera's aspect ratio within kMaxAspectMismatch.
bool sameAspectRatio(const Camera& camera, int width, int height);

// A copy of `model` whose camera takes width x height images of the same view: K's fx, skew, cx
// scale with width / camera.width and fy, cy with height / camera.height, pixel centres kept
// (c' = (c + 0.5) * f - 0.5); the base mesh's texture-frame-per-camera-pixel scale (and its
// offset) follow, at every coarse-to-fine level, so the fitter's appearance gradients stay in
// image pixels; each coarse level's image smoothing follows, so that it and a pixel's own
// footprint smooth the face as much as in the model's images. Throws Error when
// the size is not positive or the aspect ratios differ by more than kMaxAspectMismatch.
Model withCameraSize(const Model& model, int width, int height);

}  // namespace aam25d
