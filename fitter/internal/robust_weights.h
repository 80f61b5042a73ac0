#pragma once
// The robust fitters' weight mask (section 3.4): Talwar weights (eq. 32) times the visibility
// of each pixel's triangle from back-face culling (figure 5).
#include <Eigen/Core>
#include <vector>

#include "common/texture_frame.h"

namespace aam25d {

// A triangle faces the camera iff its projected winding equals that of s0p: under perspective
// projection a triangle seen from behind is mirrored. `base_orientation` holds the signed areas
// of the triangles in the frame (FitModel::baseOrientation).
std::vector<char> visibleTriangles(const TextureFrame& frame,
                                   const std::vector<Eigen::Vector2d>& image_vertices,
                                   const std::vector<double>& base_orientation);

// Self-occlusion, which back-face culling misses (a cheek behind the nose): a pixel is hidden
// when the mesh has a nearer surface at its image position. The front-facing triangles are
// rasterised into a depth buffer at image resolution; a pixel whose depth (interpolated from
// its triangle's vertex depths, `vertex_depth`, mm) lies more than `tolerance_mm` behind the
// buffer is hidden. Pixels of hidden triangles stay hidden. The buffer covers the mesh's bounding
// box clipped to the image (`image_width` x `image_height`), so its size and the rasterisation
// time are bounded by the image whatever the mesh does; pixels outside the image stay visible
// (they sample the border, and the fitter's outside-fraction test handles them).
void hideOccludedPixels(const TextureFrame& frame,
                        const std::vector<Eigen::Vector2d>& image_vertices,
                        const std::vector<double>& vertex_depth,
                        const std::vector<char>& visible_triangles,
                        const Eigen::Matrix2Xd& positions, double tolerance_mm, int image_width,
                        int image_height, std::vector<char>* pixel_visible);

// The Talwar threshold for a fixed outlier fraction: the (1 - fraction) quantile of |E| over
// the visible pixels.
float fractionThreshold(const Eigen::VectorXf& error, const std::vector<char>& pixel_visible,
                        double fraction);

struct RobustWeights {
  Eigen::VectorXf weights;    // 0/1 per pixel
  std::vector<int> outliers;  // pixels of weight 0
};

// rho(E) of eq. 32: 1 where the pixel is visible and |E| <= sigma (a single threshold, or one
// per pixel when `per_pixel_sigma` is non-empty).
RobustWeights talwarWeights(const Eigen::VectorXf& error, const std::vector<char>& pixel_visible,
                            float sigma, const Eigen::VectorXf& per_pixel_sigma);

}  // namespace aam25d
