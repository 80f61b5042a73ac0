#include "fitter/robust_weights.h"

#include <algorithm>
#include <cmath>

namespace aam25d {

std::vector<char> visibleTriangles(const TextureFrame& frame,
                                   const std::vector<Eigen::Vector2d>& image_vertices,
                                   const std::vector<double>& base_orientation) {
  std::vector<char> visible(frame.triangles.size(), 1);
  for (size_t t = 0; t < frame.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = frame.triangles[t];
    const Eigen::Vector2d e1 = image_vertices[tri[1]] - image_vertices[tri[0]];
    const Eigen::Vector2d e2 = image_vertices[tri[2]] - image_vertices[tri[0]];
    const double area = e1.x() * e2.y() - e1.y() * e2.x();
    visible[t] = area * base_orientation[t] > 0;
  }
  return visible;
}

float fractionThreshold(const Eigen::VectorXf& error, const std::vector<char>& pixel_visible,
                        double fraction) {
  std::vector<float> mags;
  mags.reserve(error.size());
  for (Eigen::Index i = 0; i < error.size(); ++i)
    if (pixel_visible[i]) mags.push_back(std::abs(error[i]));
  if (mags.empty()) return 0.f;
  const double keep = std::clamp(1.0 - fraction, 0.0, 1.0);
  const size_t k = std::min(mags.size() - 1, static_cast<size_t>(keep * (mags.size() - 1) + 0.5));
  std::nth_element(mags.begin(), mags.begin() + k, mags.end());
  return mags[k];
}

RobustWeights talwarWeights(const Eigen::VectorXf& error, const std::vector<char>& pixel_visible,
                            float sigma, const Eigen::VectorXf& per_pixel_sigma) {
  RobustWeights r;
  r.weights.resize(error.size());
  const bool per_pixel = per_pixel_sigma.size() == error.size();
  for (Eigen::Index i = 0; i < error.size(); ++i) {
    const float s = per_pixel ? per_pixel_sigma[i] : sigma;
    const bool inlier = pixel_visible[i] && std::abs(error[i]) <= s;
    r.weights[i] = inlier ? 1.f : 0.f;
    if (!inlier) r.outliers.push_back(static_cast<int>(i));
  }
  return r;
}

}  // namespace aam25d
