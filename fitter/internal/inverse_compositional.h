#pragma once
// The 2D AAM baselines of the paper's evaluation, fitted by inverse composition:
//   PO 2D  Project-Out (Matthews and Baker, "Active appearance models revisited", 2004): the
//          steepest-descent images of A0 with the appearance subspace projected out, and their
//          Hessian, are constant; each iteration warps, projects and composes.
//   SIC 2D Simultaneous Inverse Compositional (Gross, Matthews and Baker 2005): shape,
//          similarity and appearance at once; the steepest-descent images of the current
//          appearance A(lambda) and the Hessian are recomputed every iteration.
// The parameters are r = (q, p): the 4 similarity and n shape coefficients of the orthonormal
// basis S = [similarity, phi] (common/model.h ShapeModel2D). The incremental warp W(x; dr)
// moves the base mesh to s0 + S dr; its inverse is taken to first order (s0 - S dr), and the
// composition with the current piecewise affine warp averages, for each vertex, the images of
// that point under the affine maps of the triangles around it (Matthews and Baker 2004,
// section 4.1). Fit state lives in the result, never in the FitModel.
#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "fitter/internal/fit_driver.h"
#include "fitter/internal/fit_model.h"
#include "fitter/types.h"

namespace aam25d {

// N x (4 + n) steepest-descent images grad(x) . dW/dr_j (x; 0) for a texture gradient given in
// frame pixels (frame pixels per unit of r: the base mesh scale times the basis).
RowMatrixXf steepestDescent2d(const FitModel& fm, const Eigen::Matrix2Xf& gradient);

// The vertices of W(x; r) o W(x; dr)^-1 in the image: the current vertices `image_vertices`
// (the instance of r) composed with the first-order inverse of the increment dr.
std::vector<Eigen::Vector2d> composeInverseIncrement(
    const FitModel& fm, const std::vector<Eigen::Vector2d>& image_vertices,
    const Eigen::VectorXd& dr);

// The iteration of PO 2D or SIC 2D (params.algorithm), on the fit driver (fitter/internal/fit_driver.h).
std::unique_ptr<FitIteration> makeIteration2d(const FitModel& fm, const Params& params,
                                              const cv::Mat& features);

// What PO 2D or SIC 2D (params.algorithm) computes in the FitModel on first use, now.
void precompute2d(const FitModel& fm, const Params& params);

// Fitter::describe for a 2D model.
FitResult describe2d(const FitModel& fm, const cv::Mat& image, const InitialEstimate& at);

// unexplainedShare (fitter/internal/normal_equations.h) of the texture sampled at (p, similarity);
// infinite where the mesh cannot be sampled.
double unexplainedShare2d(const FitModel& fm, const cv::Mat& features, const Eigen::VectorXd& p,
                          const Eigen::Vector4d& similarity);

}  // namespace aam25d
