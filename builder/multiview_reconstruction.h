#pragma once
// 3D landmarks of rigid faces from a few uncalibrated views each (e.g. IMM views 1, 3, 4, 5: one
// face, one camera, unknown head poses), by bundle adjustment over all subjects at once:
//  - unknowns: per subject its 3D landmarks (in the frame of its first view's camera, so that
//    view's pose is the identity) and one pose per further view; shared by all subjects one focal
//    length f (square pixels, principal point at the image centre, no distortion), or a given f;
//  - gauge: a single camera cannot see a subject's size (scaling its points and translations
//    together leaves every image unchanged), so the metric scale is fixed by a prior: each
//    subject's inter-pupillary distance (between the eye-outline centres) is set to
//    inter_pupillary_mm, which makes the mean IPD that value by construction. With
//    equal_subject_distance the subjects instead keep the relative sizes implied by sitting at
//    the same distance from the camera, and one common factor sets the mean IPD;
//  - robust loss (Huber by default; Cauchy on request): rotated views are annotated less
//    precisely. On IMM Huber converges to the same f from any start; Cauchy is slower;
//  - contour landmarks slide along the face between views, so they cannot fit one rigid point:
//    poses and f come from the other landmarks only, and each contour point is then placed by
//    least squares over all views with the poses fixed (a compromise depth; its first-view
//    position stays close to that view's, the frontal contour a 2.5D AAM needs);
//  - start: each subject's first-view landmarks back-projected onto a generic face-like depth
//    profile (an ellipsoid cap) at the depth that gives the IPD prior, poses by PnP, per-subject
//    adjustment at a focal guess, then the joint adjustment with f free.
// How well f is determined depends on the perspective in the data: for IMM (faces 1-2 m away,
// landmarks good to about 3 px) the fixed-landmark RMS changes by only 0.01 px between f = 800
// and 4000 px, so the estimate (about 1680 px) is weak and a known focal length is better given.
#include <optional>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/landmarks.h"
#include "common/shape.h"

namespace aam25d {

struct MultiviewSubject {
  std::string name;                 // e.g. the IMM person number "07"
  std::vector<std::string> images;  // one per view, in the order views were asked for
  std::vector<Landmarks2D> views;   // the landmarks of each image, same count in every view
  int width = 0, height = 0;        // image size (pixels), shared by its views
};

struct MultiviewOptions {
  std::optional<double> focal_px;  // given: fixed; otherwise estimated (shared by all subjects)
  double inter_pupillary_mm = 63;  // the scale prior (adult mean, Dodgson 2004)
  std::string scheme;              // landmark scheme for the eye groups; "": the landmarks' own
  std::vector<std::vector<int>> eye_groups;  // overrides the scheme's eye outlines when given
  // Contour (jaw line) landmarks, which slide between views: kept out of the robust adjustment
  // and triangulated afterwards with the poses fixed. Unset: contourLandmarks(scheme).
  std::optional<std::vector<int>> contour_landmarks;
  bool equal_subject_distance = false;  // see the file comment
  enum class Loss { kHuber, kCauchy };
  Loss loss = Loss::kHuber;
  double robust_scale_px = 2.0;  // scale of the robust loss; <= 0: plain least squares
  double initial_focal_px = 0;   // start of the focal estimate; 0: 1.2 x the larger image side
  int max_iterations = 300;
};

struct MultiviewResult {
  double focal_px = 0;
  Camera camera;  // K of focal_px and the image centre, no distortion, the images' size
  std::vector<Points3> shapes;  // per subject, in the frame of its first view's camera, mm
  // Per subject and view: subject frame (= first view's camera) -> that view's camera; [0] is
  // the identity.
  std::vector<std::vector<RigidTransform>> view_poses;
  std::vector<double> subject_rms_px;            // reprojection RMS (point distance), all views
  std::vector<std::vector<double>> view_rms_px;  // per subject and view
  double rms_px = 0;                             // over every observation
  double mean_ipd_mm = 0;                        // of the reconstructed shapes
  int iterations = 0;  // of the joint adjustment (with a given f: the most of any subject's)
  bool converged = false;
};

// The subjects of an IMM-style folder: images NN-K* of any type listImages reads (NN person, K
// view, then anything such as the gender letter), grouped by NN (in numeric order), with the views
// listed in `views` (in that order), each with its landmark file beside it (findLandmarkFile).
// Files not named NN-K* are ignored. A person lacking one of the views, two images of one view, a
// missing landmark file or a landmark count differing from the first file's is an Error naming the
// file. The person label of an IMM-style image name (NN-K*: "NN"), or "" for another name.
std::string multiviewPersonOf(const std::string& image);
// The view number of an IMM-style image name (NN-K*: K), or -1 for another name.
int multiviewViewOf(const std::string& image);

std::vector<MultiviewSubject> collectMultiviewSubjects(const std::string& dir,
                                                       const std::vector<int>& views);

// Throws Error for fewer than two views per subject, differing landmark counts or image sizes, an
// unknown eye scheme (the scale prior needs the eyes), or a subject whose views cannot be posed.
MultiviewResult reconstructMultiview(const std::vector<MultiviewSubject>& subjects,
                                     const MultiviewOptions& options = {});

}  // namespace aam25d
