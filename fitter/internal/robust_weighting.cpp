#include "fitter/internal/robust_weighting.h"

#include <cmath>
#include <vector>

#include "fitter/internal/parallel.h"

namespace aam25d {

std::vector<char> RobustWeighting::pixelVisibility(const WarpEvaluation& ev) const {
  const TextureFrame& frame = fm_.frame();
  std::vector<char> visible(frame.pixelCount(), 1);
  if (!params_.back_face_culling && !params_.occlusion_test) return visible;
  const std::vector<char> tri = params_.back_face_culling
                                    ? visibleTriangles(frame, ev.vertices, fm_.baseOrientation())
                                    : std::vector<char>(frame.triangles.size(), 1);
  for (int i = 0; i < frame.pixelCount(); ++i) visible[i] = tri[frame.pixel_triangle[i]];
  if (params_.occlusion_test)
    hideOccludedPixels(frame, ev.vertices, ev.depths, tri, ev.positions, 3.0, ev.image_width,
                       ev.image_height, &visible);
  return visible;
}

RobustWeights RobustWeighting::operator()(const WarpEvaluation& ev,
                                          const Eigen::VectorXf& error) const {
  // Every channel of a pixel is as visible as the pixel.
  const std::vector<char> pixels = pixelVisibility(ev);
  std::vector<char> visible;
  visible.reserve(error.size());
  for (int c = 0; c < fm_.channelCount(); ++c)
    visible.insert(visible.end(), pixels.begin(), pixels.end());
  const bool mad = params_.robust_scale == RobustScale::kModelMad;
  const float sigma = mad ? 0.f : fractionThreshold(error, visible, params_.outlier_fraction);
  return talwarWeights(error, visible, sigma, mad ? fm_.madScale() : Eigen::VectorXf());
}

double weightedRms(const Eigen::VectorXf& e, const Eigen::VectorXf* w, int threads) {
  const int n = static_cast<int>(e.size());
  const int chunks = chunkCount(threads, n);
  std::vector<double> sums(chunks, 0.0), counts(chunks, 0.0);
  parallelChunks(threads, n, [&](int chunk, int begin, int end) {
    double sum = 0, count = 0;
    for (int i = begin; i < end; ++i) {
      const double wi = w ? (*w)[i] : 1.0;
      sum += wi * double(e[i]) * e[i];
      count += wi;
    }
    sums[chunk] = sum;
    counts[chunk] = count;
  });
  double sum = 0, count = 0;  // in chunk order: one thread's sum on one thread
  for (int c = 0; c < chunks; ++c) {
    sum += sums[c];
    count += counts[c];
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

}  // namespace aam25d
