#pragma once
// The 3D-to-2D piecewise affine warp W(x_p, p, q) (paper section 2.4) and the backward warp of an
// image into the texture frame with bilinear sampling. One implementation for builder and fitter.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "common/model.h"
#include "common/texture_frame.h"

namespace aam25d {

// Image positions of the mesh vertices for shape parameters p and a pose (PDM frame -> camera):
// the PDM instance (eq. 1), its contour vertices slid to the pose's silhouette (common/
// contour_slide.h), projected by the full perspective camera with distortion (eq. 8).
std::vector<Eigen::Vector2d> projectedMesh(const Model& model, const Eigen::VectorXd& p,
                                           const RigidTransform& pose);

// W(x_p) for every frame pixel: each pixel's barycentric combination of the image positions of
// its triangle's vertices (eq. 9), i.e. one affine map per triangle.
Eigen::Matrix2Xd warpPositions(const TextureFrame& frame,
                               const std::vector<Eigen::Vector2d>& image_vertices);

// The same for pixels [begin, end) only, into `out` (2 x N, allocated by the caller): what a
// caller splitting the frame across threads runs per piece.
void warpPositionsInto(const TextureFrame& frame,
                       const std::vector<Eigen::Vector2d>& image_vertices, int begin, int end,
                       Eigen::Matrix2Xd* out);

// Converts an 8-bit or float image with 1, 3 or 4 channels to one float grey channel.
cv::Mat toGreyFloat(const cv::Mat& image);

// I(W(x_p)): bilinear samples of a CV_32F image of C channels at the N positions (pixel centres
// at integer coordinates), channel-major: entry c N + i is channel c at position i
// (common/features.h). Positions outside the image sample the nearest border pixel and are
// counted once each in `outside` (if given).
Eigen::VectorXf sampleBilinear(const cv::Mat& image, const Eigen::Matrix2Xd& positions,
                               int* outside = nullptr);

// The same for positions [begin, end) only, into `values` (N x C, allocated by the caller);
// returns how many of them were outside.
int sampleBilinearInto(const cv::Mat& image, const Eigen::Matrix2Xd& positions, Eigen::Index begin,
                       Eigen::Index end, Eigen::VectorXf* values);

// The whole backward warp: image (1 or C channels) -> texture vector over the frame's pixels.
Eigen::VectorXf warpToFrame(const cv::Mat& grey, const TextureFrame& frame,
                            const std::vector<Eigen::Vector2d>& image_vertices,
                            int* outside = nullptr);

// One channel of a texture vector back as a frame-sized image (CV_32F; `background` outside
// the mesh).
cv::Mat textureToImage(const TextureFrame& frame, const Eigen::VectorXf& texture,
                       float background = 0.f, int channel = 0);

}  // namespace aam25d
