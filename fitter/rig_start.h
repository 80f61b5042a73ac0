#pragma once
// Starts for the multi-view fit (fitter/multiview_fitter.h) in camera 1's frame: one view's
// estimate carried through the rig, or the 2D landmarks of several views (each view's own
// single-view fit, or landmark files) triangulated and the PDM placed on them. Triangulated
// points fix what one view's estimate cannot: the face's depth and size.
#include <Eigen/Core>
#include <vector>

#include "common/model.h"
#include "fitter/multiview_fitter.h"
#include "fitter/types.h"

namespace aam25d {

// An estimate whose pose is in `view`'s frame, in camera 1's frame (p and lambda as they are).
InitialEstimate startInCamera1(const InitialEstimate& in_view, const RigView& view);

// Linear triangulation (DLT on the undistorted, normalised rays) of one point seen by the views
// whose entry in `seen` is true; camera 1's frame, mm. Needs two such views.
Eigen::Vector3d triangulateInRig(const std::vector<RigView>& views,
                                 const std::vector<Eigen::Vector2d>& pixels,
                                 const std::vector<bool>& seen);

// `landmarks[k]`: view k's model landmarks in its image, or empty where the view has none;
// at least two views must have them. Every landmark is triangulated; the PDM is placed on the
// points by a rigid fit of its shape (Umeyama, no scale: the PDM is metric), then its shape
// parameters by least squares with the PDM's variances as a ridge (shrunk by the residual's
// variance, clamped to 3 sd), twice. Throws Error for fewer than two views with landmarks or
// a landmark count that is not the model's.
InitialEstimate startFromViewLandmarks(const Model& model, const std::vector<RigView>& views,
                                       const std::vector<std::vector<Eigen::Vector2d>>& landmarks);

// `start` (camera 1's frame) moved along camera 1's rays to `ratio` times its distance and
// grown to `ratio` times its size through the size mode of `sized` (a MultiViewFitter's
// viewModel: the size mode last, fitter/size_mode.h), so that camera 1 sees it nearly as before
// while the other views see it elsewhere: the one-view fit's depth, which its size trades
// against, searched through the other views. Throws Error for a start of another shape count.
InitialEstimate startAtDepth(const Model& sized, const InitialEstimate& start, double ratio);

}  // namespace aam25d
