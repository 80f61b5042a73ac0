#pragma once
// Contour (silhouette) landmarks, such as the iBUG jaw line, are not fixed points on the face:
// each view marks where its own line of sight grazes the face, so between views 20-40 degrees
// apart they slide along the surface and do not triangulate. Our choice, per frame:
//  - the reference view is the camera that sees the face most frontally (the contour as seen
//    frontally is what a 2.5D AAM fitted to a face image needs);
//  - a contour landmark keeps the views that agree with the reference view (their pair
//    triangulates within the slide threshold) and is triangulated from those;
//  - if no other view agrees, its depth is re-derived: the point is placed on the reference
//    view's ray at the depth of the all-view triangulation, and the other views' observations
//    are counted as slid (reported, not used).
// The limit: two views only see the part of a slide that crosses the epipolar lines. The part
// along them (mostly horizontal for a horizontal rig) is indistinguishable from a change of
// depth, so it biases the contour points' depth rather than showing up as a slide.
#include <optional>
#include <string>
#include <vector>

#include "calib/triangulation.h"
#include "common/rig.h"
#include "common/shape.h"

namespace aam25d {

// True for the landmarks of `scheme` that lie on the occluding contour: the scheme's contour in
// common/landmark_schemes.h (iBUG 68: points 1-17; IMM 58: points 1-13); none for an unknown one.
std::vector<bool> contourLandmarks(const std::string& scheme, int count);

// Index of the camera (among those with present[c]) whose view of the face is most frontal:
// smallest angle between the face normal (thinnest principal axis of the fixed landmarks,
// oriented toward the rig) and the direction from the face centre to the camera centre.
int mostFrontalCamera(const Rig& rig, const Points3& fixed_points,
                      const std::vector<bool>& present);

struct ContourTriangulation {
  TriangulatedPoint point;  // rms_px / views over the observations used
  std::vector<bool> used;   // per camera
  int slid = 0;             // observations not used because they slid
};

// observations[c]: the landmark in camera c (nullopt where unseen). `all_views` is the ordinary
// triangulation from every view. A view agrees with the reference view when the two-view
// triangulation of the pair reprojects within slide_px in both.
ContourTriangulation triangulateContourLandmark(
    const Rig& rig, const std::vector<std::optional<Eigen::Vector2d>>& observations,
    const TriangulatedPoint& all_views, int reference, double slide_px,
    const TriangulationOptions& options);

}  // namespace aam25d
