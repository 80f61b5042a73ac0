#pragma once
// 2D AAMs of the fitter fixture's captures for the 2D and 2D+3D baseline tests, and renders of
// their known instances.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <random>

#include "common/model.h"
#include "fitter/types.h"

namespace aam25d::test {

// A 2D AAM of the fixture's camera-1 training images, built once by aam25d-build --2d.
const Model& model2d();

// model2d() carrying the fixture's metric 3D PDM as its 2D+3D shape model (source "metric"):
// the same landmarks, so renders of projected 3D instances have a known 3D truth.
const Model& model2d3d();

// The 2D instance (q, p, lambda) rendered over `background`: each triangle of the appearance
// texture mapped by its own affine piece (the forward form of the piecewise affine warp).
cv::Mat render2d(const Model& model, const Eigen::Vector4d& q, const Eigen::VectorXd& p,
                 const Eigen::VectorXd& lambda, const cv::Mat& background);

// A start off the instance (q, p) as the 2D fit tests draw it: p + N(0, sigma_p) per mode (eq. 48
// with k = 1), the similarity scaled by 1 + N(0, 0.03), turned by N(0, 3) degrees and shifted by
// N(0, 2) px per axis (the draws from `g` and `rng` in that order).
InitialEstimate perturbedStart2d(const Model& model, const Eigen::Vector4d& q,
                                 const Eigen::VectorXd& p, std::mt19937& rng,
                                 std::normal_distribution<double>& g);

// A similarity that puts the mean shape at the image centre, `scale` times its size, turned.
Eigen::Vector4d centredSimilarity(const Model& model, double scale, double angle_deg,
                                  Eigen::Vector2d shift = Eigen::Vector2d::Zero());

}  // namespace aam25d::test
