#pragma once
// The memory-traffic floor of one 2.5D fitting iteration at a model's sizes, for
// aam25d-bench-fit to print beside each algorithm: one fused pass over the samples that does
// what any iteration must, and nothing more. Per sample:
//   - the piecewise affine warp (its triangle's barycentric weights of the projected vertices);
//   - the bilinear image value there;
//   - the residual against A0 + A lambda, and A^T e in the same pass over the float basis;
//   - its triangle's 6 x 6 vertex terms, J^T J and J^T e, with J the mean appearance's gradient
//     times the barycentric weights.
// Written for speed with no regard to the fitter's structure (per-thread accumulators, the
// fitter's chunking), so the ratio of an algorithm's time to it is the gap left to close.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "fitter/internal/fit_model.h"

namespace aam25d {

// Median milliseconds of `reps` passes (after one warm-up) on `threads` threads (0: all cores),
// over `image` (any 8-bit or float image; converted to float grey once, outside the timing)
// with the mesh vertices at `vertices` (image pixels, one per model vertex) and appearance
// parameters `lambda` (the basis' m + 2).
double memoryFloorMs(const FitModel& fm, const cv::Mat& image,
                     const std::vector<Eigen::Vector2d>& vertices, const Eigen::VectorXf& lambda,
                     int threads, int reps);

}  // namespace aam25d
