#include "memory_floor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/statistics.h"
#include "fitter/internal/parallel.h"

namespace aam25d {

namespace {

// One thread's sums: A^T e, and per triangle J^T J (6 x 6) beside J^T e.
struct Sums {
  Eigen::VectorXf ate;
  std::vector<Eigen::Matrix<float, 6, 7>> triangle;
  float sse = 0;
};

// What the pass reads per sample besides the basis, laid out once (not timed): its triangle and
// two of its barycentric weights (the third is 1 minus them), in float.
struct Layout {
  std::vector<int> triangle;
  Eigen::Matrix2Xf weights;
};

float bilinear(const cv::Mat& img, float x, float y) {
  x = std::clamp(x, 0.f, img.cols - 1.001f);
  y = std::clamp(y, 0.f, img.rows - 1.001f);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = x - x0, fy = y - y0;
  const float* r0 = img.ptr<float>(y0) + x0;
  const float* r1 = img.ptr<float>(y0 + 1) + x0;
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

void pass(const FitModel& fm, const Layout& layout, const cv::Mat& grey,
          const std::vector<Eigen::Vector2d>& vertices, const Eigen::VectorXf& lambda, int threads,
          std::vector<Sums>* per_thread) {
  const TextureFrame& frame = fm.frame();
  const RowMatrixXf& basis = fm.basis();
  const Eigen::VectorXf& mean = fm.mean();
  const Eigen::Matrix2Xf& grad = fm.meanGradient();
  const int samples = fm.sampleCount();
  const int m = static_cast<int>(basis.cols());
  // Per triangle, this iteration's warp: x = v2 + w0 (v0 - v2) + w1 (v1 - v2).
  const int triangles = static_cast<int>(frame.triangles.size());
  Eigen::Matrix<float, 6, Eigen::Dynamic> warp(6, triangles);
  for (int t = 0; t < triangles; ++t) {
    const Eigen::Vector3i& tri = frame.triangles[t];
    const Eigen::Vector2d v2 = vertices[tri[2]];
    warp.col(t) << (vertices[tri[0]] - v2).cast<float>(), (vertices[tri[1]] - v2).cast<float>(),
        v2.cast<float>();
  }
  parallelChunks(threads, samples, [&](int chunk, int begin, int end) {
    Sums& s = (*per_thread)[chunk];
    s.ate.setZero();
    for (auto& t : s.triangle) t.setZero();
    float sse = 0;  // local: the threads' Sums share cache lines
    for (int i = begin; i < end; ++i) {
      const int t = layout.triangle[i];
      const float w0 = layout.weights(0, i), w1 = layout.weights(1, i), w2 = 1 - w0 - w1;
      const auto c = warp.col(t);
      const float x = c[4] + w0 * c[0] + w1 * c[2];
      const float y = c[5] + w0 * c[1] + w1 * c[3];
      // Eigen's packets: a plain float loop's sum is not vectorised without -ffast-math.
      const Eigen::Map<const Eigen::VectorXf> a(basis.data() + static_cast<long>(i) * m, m);
      const float e = bilinear(grey, x, y) - mean[i] - a.dot(lambda);
      s.ate.noalias() += e * a;
      const float gx = grad(0, i), gy = grad(1, i);
      Eigen::Matrix<float, 6, 1> j;
      j << w0 * gx, w0 * gy, w1 * gx, w1 * gy, w2 * gx, w2 * gy;
      Eigen::Matrix<float, 1, 7> row;
      row << j.transpose(), e;
      s.triangle[t].noalias() += j * row;
      sse += e * e;
    }
    s.sse = sse;
  });
}

}  // namespace

double memoryFloorMs(const FitModel& fm, const cv::Mat& image,
                     const std::vector<Eigen::Vector2d>& vertices, const Eigen::VectorXf& lambda,
                     int threads, int reps) {
  if (static_cast<int>(vertices.size()) != fm.vertexCount())
    throw Error("memory floor: " + std::to_string(vertices.size()) + " vertices for a model of " +
                std::to_string(fm.vertexCount()));
  if (lambda.size() != fm.basis().cols())
    throw Error("memory floor: lambda has " + std::to_string(lambda.size()) + " entries");
  if (fm.sampleCount() != fm.frame().pixelCount())
    throw Error("memory floor: one channel per pixel (grey models) only");
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  grey.convertTo(grey, CV_32F);
  const int chunks = chunkCount(threads, fm.sampleCount());
  std::vector<Sums> sums(chunks);
  for (Sums& s : sums) {
    s.ate.resize(fm.basis().cols());
    s.triangle.resize(fm.frame().triangles.size());
  }
  Layout layout;
  layout.triangle = fm.frame().pixel_triangle;
  layout.weights = fm.frame().weights.topRows(2).cast<float>();
  std::vector<double> ms;
  float sink = 0;
  for (int r = 0; r <= reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    pass(fm, layout, grey, vertices, lambda, threads, &sums);
    // The threads' sums combined, as an iteration must before it solves.
    for (size_t c = 1; c < sums.size(); ++c) {
      sums[0].ate += sums[c].ate;
      for (size_t t = 0; t < sums[0].triangle.size(); ++t)
        sums[0].triangle[t] += sums[c].triangle[t];
    }
    const double elapsed =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    sink += sums[0].ate.sum() + sums[0].sse;
    if (r > 0) ms.push_back(elapsed);  // r = 0 warms the caches and the thread team
  }
  if (!std::isfinite(sink)) throw Error("memory floor: non-finite sums");
  return median(ms);
}

}  // namespace aam25d
