#pragma once
// A model fitted through another camera than the one it was built with. Nothing in a 2.5D AAM
// is tied to the build camera: the shape model is metric, the appearance lives in the base-mesh
// frame, the base pose is only the parameterisation's reference. What the model derived from its
// camera is re-derived here: the frame's scale per image pixel (the efficient algorithms'
// gradients) and each coarse level's image smoothing. The detector box relations are ratios of
// the face's own extent to the box and stay as they are.
#include <string>

#include "common/camera.h"
#include "common/model.h"

namespace aam25d {

// "640x480": an image size as messages write it.
std::string sizeText(int width, int height);

// Relative difference of the two sizes' aspect ratios beyond which withCameraSize refuses.
inline constexpr double kMaxAspectMismatch = 0.01;

// True when width x height has the model camera's aspect ratio within kMaxAspectMismatch.
bool sameAspectRatio(const Camera& camera, int width, int height);

// `camera` taking width x height images of the same view: K's fx, skew, cx scale with
// width / camera.width and fy, cy with height / camera.height, pixel centres kept
// (c' = (c + 0.5) * f - 0.5); the distortion stays. Throws Error for a non-positive size.
Camera rescaledCamera(const Camera& camera, int width, int height);

// A copy of a 2.5D `model` that fits images of `camera` (intrinsics, distortion, image size):
// every level's base mesh keeps its frame; its scale and offset (frame = scale * pixel + offset)
// follow the least-squares similarity between the mean shape's projections at the base pose
// through the model's camera and through `camera`; each coarse level's smoothing is recomputed so
// that it and a pixel's own footprint smooth the face as much as in the model's images. Throws
// Error for a 2D model (it has no camera) or an invalid camera (K not an intrinsic matrix, no size,
// a distortion model the projection does not read).
Model withCamera(const Model& model, const Camera& camera);

// A copy of a 2.5D `model` that fits the images of another camera of the rig the model's
// camera belongs to: `camera` sees camera 1's points at camera1_to_view (x_view = R x_1 + t, as
// common/rig.h), so the copy's base pose is camera1_to_view * base_pose (the same fit state's
// pose offset is then the same head pose in every view: the multi-view fit's shared pose), and
// the frame similarity is transferred as withCamera does, from the mean shape's projection by
// the model's camera at its base pose to its projection by `camera` at the new one. The model
// itself for its own camera at the identity.
Model withView(const Model& model, const Camera& camera, const RigidTransform& camera1_to_view);

// withCamera with the model's camera rescaled to width x height: images of another size taken
// with the same camera (e.g. a video recorded at half the calibration resolution). Throws Error
// when the aspect ratios differ by more than kMaxAspectMismatch (another camera: withCamera).
Model withCameraSize(const Model& model, int width, int height);

}  // namespace aam25d
