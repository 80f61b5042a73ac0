#pragma once
// The face's size as one more shape mode, for the fits that can measure it: several calibrated
// views (fitter/multiview_fitter.h). The PDM is built from shapes that generalised Procrustes
// analysis brought to one size (builder/gpa.h), so its modes hold a face's proportions but not
// its size; one view cannot tell size from depth anyway, but a rig can, and a face of another
// size than the mean cannot be matched in two views at once without it.
#include <Eigen/Core>

#include "common/model.h"

namespace aam25d {

// The spread of adult face sizes around the mean, as a share of it (one standard deviation):
// bizygomatic and head breadths vary by about 4-5 % within a sex and a little more pooled
// (Farkas, "Anthropometry of the Head and Face", 1994). The size mode's prior; its data term
// outweighs it wherever two views see the face.
constexpr double kFaceSizeSd = 0.05;

// `model` with the size mode appended to its PDM: the mean shape about its centroid, made
// orthogonal to the existing modes and normalised, with the variance of a size factor of
// standard deviation `size_sd` (mm^2). The coarse levels keep their modes (the size mode is
// the last). Throws Error for a 2D model or a size_sd that is not positive.
Model withSizeMode(const Model& model, double size_sd = kFaceSizeSd);

// The shape s0 + Phi p's centroid size against the mean shape's (1 = the mean's size).
double sizeRatio(const ShapeModel& pdm, const Eigen::VectorXd& p);

}  // namespace aam25d
