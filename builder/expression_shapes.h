#pragma once
// Expression shapes for a multi-view build. The rigid reconstruction
// (builder/multiview_reconstruction.h) gives each person one 3D shape from views that show one
// rigid face (IMM views 1, 3, 4, 5: neutral, turned, lit); the person's other images (IMM views
// 2 and 6: a smile, an expression of their choice) are non-rigid and cannot join it, so a PDM
// of the reconstructed shapes alone has no expression modes and fits a smiling mouth no better
// than its neutral one. Each such image is lifted onto 3D instead: the person's shape is posed
// in it by PnP on the points that kept their place, and every landmark is put on its image ray
// at the depth the posed shape has there. Exact for a change of expression that moves points
// across that view's image plane; what it misses is the change in depth, which for a frontal
// view of a smile is the smallest part.
#include <string>
#include <vector>

#include "builder/multiview_reconstruction.h"
#include "common/camera.h"
#include "common/landmarks.h"
#include "common/shape.h"

namespace aam25d {

struct LiftedShape {
  std::string image;
  int subject = 0;         // index into the reconstruction's subjects
  Points3 shape;           // in the image's camera frame, mm
  RigidTransform pose;     // the person's shape (its frame) -> the image's camera
  double pose_rms_px = 0;  // reprojection RMS of the posed shape over the points that kept place
  int pose_points = 0;     // how many did
};

// Lifts `landmarks` (pixels, one per point of `shape`) onto 3D: `shape` posed by PnP through
// `camera` on the points outside `contour` (the jaw line slides between views), then again on
// those within twice the median reprojection error of the last pose until that set stays the
// same (at most 10 rounds; a moved mouth or brow drops out); each landmark then lies on its ray
// at the posed shape's depth of that point. Throws Error when fewer than 6 points are left to
// pose it or the pose puts the face behind the camera.
LiftedShape liftOntoDepth(const Points3& shape, const Camera& camera, const Landmarks2D& landmarks,
                          const std::vector<bool>& contour);

// The images in `dir` of the reconstructed subjects (IMM names NN-K*) whose view is not one of
// `views`, each lifted onto its person's reconstructed shape (result.shapes, result.camera).
// An image without a landmark file is skipped and named in `warnings`; one of another size or
// landmark count is an Error naming the file.
std::vector<LiftedShape> liftOtherViews(const std::string& dir, const std::vector<int>& views,
                                        const std::vector<MultiviewSubject>& subjects,
                                        const MultiviewResult& result,
                                        const std::vector<bool>& contour,
                                        std::vector<std::string>* warnings);

}  // namespace aam25d
