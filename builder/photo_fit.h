#pragma once
// Fits the metric 3D PDM to the landmarks of a photograph whose camera nobody calibrated: the
// focal length is one more unknown, beside the shape p and the 6-DOF pose, for a pinhole with
// its principal point at the image centre and no distortion (aam25d-fit's camera of such a
// photograph, fitter/fitter_cache.h).
//
// Cost minimised, with f the focal length (pixels) and f0 that of the prior's field of view:
//   sum_i w_i ||project(f, R (s0_i + Phi_i p) + t) - x_i||^2
//     + prior_weight * (sum_j p_j^2 / sigma_j^2 + (ln f - ln f0)^2 / focal_log_sd^2)
// the MAP estimate under landmark noise of variance prior_weight (px^2), the PDM's shape prior
// and a log-normal prior on the focal length. A face seen from half a metre shows enough
// perspective for the landmarks to place f; a distant one leaves it to the prior, where the
// pose and shape hardly depend on it.
#include <optional>
#include <string>

#include "builder/pdm_landmark_fit.h"
#include "common/camera.h"
#include "common/landmarks.h"
#include "common/model.h"
#include "common/shape.h"

namespace aam25d {

struct PhotoFitOptions {
  PdmFitOptions fit;
  double prior_fov_deg = 60.0;  // f0: this field of view across the longer side
  double focal_log_sd = 0.5;    // the prior's deviation of ln f (a factor of 1.65)
  // A fit is implausible (implausiblePhotoFit) when its landmark RMS exceeds this share of the
  // landmarks' extent (the diagonal of their bounding box), or its shape lies beyond this many
  // standard deviations of the PDM (the Mahalanobis distance of p). A lab PDM of 30 persons
  // places 1 in 3 in-the-wild photographs beyond 8 and 1 in 25 beyond 12, all of them with
  // their landmarks met to a few pixels: the bound catches landmarks of no face, not faces the
  // PDM has not seen.
  double max_rms_share = 0.04;
  double max_shape_sigmas = 12.0;
};

struct PhotoFit {
  PdmFit fit;     // p, pose (PDM frame -> the photograph's camera), RMS
  Camera camera;  // the fitted pinhole: fx = fy = f, principal point at the image centre
};

// Throws Error naming landmarks.source as fitPdmToLandmarks does (a landmark count other than
// the PDM's, non-finite landmarks, a pose that cannot be initialised).
PhotoFit fitPdmToPhotograph(const ShapeModel& pdm, int width, int height,
                            const Landmarks2D& landmarks, const PhotoFitOptions& options = {});

// The photograph's landmarks lifted onto 3D, in its camera's frame (mm): each on its image ray
// at the depth the fitted instance has at that vertex (as builder/expression_shapes.h lifts a
// lab person's expressions). A training shape with the photograph's own outline, expression and
// identity across the image plane and the PDM's depths along the ray.
// With `curves` (the model's contour curves, as the fit slid them), a contour landmark is slid
// back to the PDM's convention (the base pose's silhouette; common/contour_slide.h).
Points3 liftedPhotographShape(const ShapeModel& pdm, const PhotoFit& fit,
                              const Landmarks2D& landmarks,
                              const std::vector<ContourCurve>& curves = {});

// Why a photograph's fit is not a face the PDM explains (the landmarks of another face, of
// another scheme's order, or a gross annotation error), or nullopt when it is plausible.
std::optional<std::string> implausiblePhotoFit(const ShapeModel& pdm, const PhotoFit& fit,
                                               const Landmarks2D& landmarks,
                                               const PhotoFitOptions& options = {});

}  // namespace aam25d
