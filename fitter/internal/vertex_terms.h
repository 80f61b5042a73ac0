#pragma once
// B^T W B and B^T W E of the shared Gauss-Newton core (fitter/internal/normal_equations.h):
// per triangle sums of each pixel's barycentric weights times its gradient products, scattered
// onto the triangle's vertices. The frame's pixels lie in raster order, so a row crosses a
// triangle in one run of consecutive pixels; the sums run run by run (8 pixels per step where the
// CPU has AVX2), from the barycentric weights in float, laid out once per model.
#include <Eigen/Core>
#include <vector>

#include "common/texture_frame.h"

namespace aam25d {

struct VertexTerms {
  Eigen::MatrixXd BtWB;  // 2v x 2v
  Eigen::VectorXd BtWE;  // 2v
};

// What the sums read of a frame besides the textures: its runs of consecutive pixels of one
// triangle, and the barycentric weights as three float arrays.
struct PixelRuns {
  std::vector<int> begin;     // first pixel of each run; a last entry holds the pixel count
  std::vector<int> triangle;  // each run's triangle
  std::vector<float> w0, w1, w2;
};
PixelRuns pixelRunsOf(const TextureFrame& frame);

// `gradient` is the per-sample image (or appearance) gradient in camera pixels, `error` E(x),
// `weights` the robust weights (nullptr: all one), each over the C x N samples of a texture of
// C channels (common/features.h): the sums run over the channels too.
VertexTerms vertexTerms(const TextureFrame& frame, const PixelRuns& runs,
                        const Eigen::Matrix2Xf& gradient, const Eigen::VectorXf& error,
                        const Eigen::VectorXf* weights, int threads);

}  // namespace aam25d
