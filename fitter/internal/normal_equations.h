#pragma once
// The one Gauss-Newton core the eight algorithms share. The steepest-descent images of the
// paper (eqs. 14, 21, 29, 30) are never formed pixel by pixel: the warp moves each pixel by its
// three triangle vertices (eqs. 41, 44), so SD = B V with
//   B (N x 2v): row x holds w_k(x) grad(x) at columns (2k, 2k+1) of its triangle's vertices,
//   V (2v x (n+6)): the vertex Jacobians d(x_k, y_k)/d(p, q) (eqs. 43, 46),
// and every Hessian block follows from the small products B^T W B, B^T W E and B^T W A. The
// result equals the paper's sum over pixels of SD^T W SD exactly (up to rounding).
#include <Eigen/Core>
#include <vector>

#include "common/texture_frame.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/vertex_terms.h"

namespace aam25d {

// B^T A over the samples listed (all when `pixels` is null), 2v x M, unweighted. The robust
// fitters' B^T W A with 0/1 weights is B^T A minus this over the outliers.
Eigen::MatrixXd gradientBasisCoupling(const TextureFrame& frame, const Eigen::Matrix2Xf& gradient,
                                      const RowMatrixXf& basis, const std::vector<int>* pixels,
                                      int threads);

// Per triangle, d(frame position) / d(image position) of the warp's affine piece: the inverse
// of dW/dx_p. Efficient gradients (of the appearance, in frame pixels) map into image pixels
// through it. A triangle seen from behind gets zero; the singular values are capped at
// `max_gain` (frame pixels per image pixel).
std::vector<Eigen::Matrix2f> frameFromImageJacobians(
    const TextureFrame& frame, const std::vector<Eigen::Vector2d>& image_vertices, double max_gain);

// The same for the whole mesh at once: the inverse of the least-squares 2D similarity that maps
// the frame vertices onto the image vertices (its rotation and scale), for every triangle.
std::vector<Eigen::Matrix2f> frameFromImageSimilarity(
    const TextureFrame& frame, const std::vector<Eigen::Vector2d>& image_vertices);

// g_image(x) = g_frame(x) J_t(x), per sample (row vector times J).
Eigen::Matrix2Xf imageGradient(const TextureFrame& frame, const Eigen::Matrix2Xf& frame_gradient,
                               const std::vector<Eigen::Matrix2f>& J, int threads = 1);

// B^T A (2v x M) from FitModel::triangleCoupling contracted with (1, lambda): the sums per
// triangle, slot and frame axis, mapped into image pixels by each triangle's J.
Eigen::MatrixXd couplingFromTriangles(const TextureFrame& frame, const Eigen::VectorXf& contracted,
                                      const std::vector<Eigen::Matrix2f>& J, int M);

// The same from FitModel::vertexCoupling when one Jacobian J maps every triangle.
Eigen::MatrixXd couplingFromVertices(const Eigen::VectorXf& contracted, const Eigen::Matrix2f& J,
                                     int v, int M);

// A^T W A for 0/1 weights: the identity of the orthonormal basis minus the outliers' part.
Eigen::MatrixXd weightedBasisGram(const RowMatrixXf& basis, const std::vector<int>& outliers);

// A^T (w .* e) (w null: all one).
Eigen::VectorXd basisProject(const RowMatrixXf& basis, const Eigen::VectorXf& e,
                             const Eigen::VectorXf* weights, int threads);

// The RMS of the error with the appearance projected out, warped - A0 - A A^T (warped - A0)
// (PO's residual), `lambda` receiving the projection A^T (warped - A0).
double projectedOutResidual(const FitModel& fm, const Eigen::VectorXf& warped,
                            Eigen::VectorXd* lambda, int threads);

// What the appearance leaves unexplained of a sampled texture `warped`: projectedOutResidual
// over the RMS of `warped` about its offset (its own average; for a whitened model its
// projection on the whitened constant texture): the square root of 1 - R^2, at most one for a
// model whose basis holds the offset, infinite for a constant texture.
double unexplainedShare(const FitModel& fm, const Eigen::VectorXf& warped);

// A0 + A lambda.
Eigen::VectorXf appearanceInstance(const FitModel& fm, const Eigen::VectorXd& lambda, int threads);

// a = A0 + A lambda and A^T warped in one pass over the basis: each row of A is loaded once for
// both products (fitter/internal/basis_kernels.h); with `error`, also a - warped.
Eigen::VectorXd appearanceAndProjection(const FitModel& fm, const Eigen::VectorXd& lambda,
                                        const Eigen::VectorXf& warped, int threads,
                                        Eigen::VectorXf* appearance,
                                        Eigen::VectorXf* error = nullptr);

// Solves H x = b by a symmetric factorisation, with a tiny ridge if H is singular (e.g. a
// robust fit whose visible pixels cannot constrain a parameter).
Eigen::VectorXd solveSymmetric(const Eigen::MatrixXd& H, const Eigen::VectorXd& b);

}  // namespace aam25d
