#include "common/warp.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/contour_slide.h"
#include "common/cpu_features.h"
#include "common/error.h"
#include "common/pdm.h"

namespace aam25d {

std::vector<Eigen::Vector2d> projectedMesh(const Model& model, const Eigen::VectorXd& p,
                                           const RigidTransform& pose) {
  return projectPoints(model.camera, pose,
                       slidShape(model.contour_curves, shapeInstance(model.pdm, p), pose));
}

Eigen::Matrix2Xd warpPositions(const TextureFrame& frame,
                               const std::vector<Eigen::Vector2d>& image_vertices) {
  Eigen::Matrix2Xd out(2, frame.pixelCount());
  warpPositionsInto(frame, image_vertices, 0, frame.pixelCount(), &out);
  return out;
}

void warpPositionsInto(const TextureFrame& frame,
                       const std::vector<Eigen::Vector2d>& image_vertices, int begin, int end,
                       Eigen::Matrix2Xd* out) {
  if (image_vertices.size() != frame.vertices.size())
    throw Error("warp: " + std::to_string(image_vertices.size()) +
                " image vertices for a mesh of " + std::to_string(frame.vertices.size()));
  if (out->cols() != frame.pixelCount() || begin < 0 || end > frame.pixelCount())
    throw Error("warp: the positions do not match the frame");
  for (int i = begin; i < end; ++i) {
    const Eigen::Vector3i& t = frame.triangles[frame.pixel_triangle[i]];
    out->col(i) = frame.weights(0, i) * image_vertices[t[0]] +
                  frame.weights(1, i) * image_vertices[t[1]] +
                  frame.weights(2, i) * image_vertices[t[2]];
  }
}

cv::Mat toGreyFloat(const cv::Mat& image) {
  if (image.empty()) throw Error("warp: empty image");
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  else if (image.channels() == 1)
    grey = image;
  else
    throw Error("warp: images must have 1, 3 or 4 channels");
  cv::Mat out;
  grey.convertTo(out, CV_32F);
  return out;
}

namespace {

#ifdef AAM25D_HAVE_AVX2_KERNELS
// Grey samples of positions [begin, end), 8 per step, by the scalar loop's own operations in the
// same order (compiled without FMA: no contraction), so the values are the scalar loop's. A step
// with a position outside the image (or not finite) is left to the scalar loop: returns where the
// vector steps stopped, having filled [begin, that).
AAM25D_AVX2_ONLY Eigen::Index sampleGreyAvx2(const cv::Mat& image, const double* xy,
                                             Eigen::Index begin, Eigen::Index end, float* v) {
  const int w = image.cols, h = image.rows;
  if (w < 2 || h < 2 || !image.isContinuous()) return begin;
  const float* data = image.ptr<float>(0);
  const __m256d lo = _mm256_setzero_pd();
  const __m256d hi_x = _mm256_set1_pd(w - 1.0), hi_y = _mm256_set1_pd(h - 1.0);
  const __m128i max_x0 = _mm_set1_epi32(w - 2), max_y0 = _mm_set1_epi32(h - 2);
  const __m128i stride = _mm_set1_epi32(w);
  const __m256 one = _mm256_set1_ps(1.f);
  Eigen::Index i = begin;
  for (; i + 8 <= end; i += 8) {
    __m128i index[2];
    __m128 fx[2], fy[2];
    bool inside = true;
    for (int half = 0; half < 2; ++half) {
      // Four (x, y) pairs: x0 y0 x1 y1 | x2 y2 x3 y3 -> x0 x2 x1 x3 and y0 y2 y1 y3, reordered.
      const __m256d a = _mm256_loadu_pd(xy + 2 * (i + 4 * half));
      const __m256d b = _mm256_loadu_pd(xy + 2 * (i + 4 * half) + 4);
      const __m256d x = _mm256_permute4x64_pd(_mm256_unpacklo_pd(a, b), 0xD8);
      const __m256d y = _mm256_permute4x64_pd(_mm256_unpackhi_pd(a, b), 0xD8);
      const __m256d ok = _mm256_and_pd(
          _mm256_and_pd(_mm256_cmp_pd(x, lo, _CMP_GE_OQ), _mm256_cmp_pd(y, lo, _CMP_GE_OQ)),
          _mm256_and_pd(_mm256_cmp_pd(x, hi_x, _CMP_LE_OQ), _mm256_cmp_pd(y, hi_y, _CMP_LE_OQ)));
      if (_mm256_movemask_pd(ok) != 0xF) {
        inside = false;
        break;
      }
      const __m128i x0 = _mm_min_epi32(_mm256_cvttpd_epi32(x), max_x0);
      const __m128i y0 = _mm_min_epi32(_mm256_cvttpd_epi32(y), max_y0);
      fx[half] = _mm256_cvtpd_ps(_mm256_sub_pd(x, _mm256_cvtepi32_pd(x0)));
      fy[half] = _mm256_cvtpd_ps(_mm256_sub_pd(y, _mm256_cvtepi32_pd(y0)));
      index[half] = _mm_add_epi32(_mm_mullo_epi32(y0, stride), x0);
    }
    if (!inside) break;
    const __m256i at = _mm256_set_m128i(index[1], index[0]);
    const __m256i below = _mm256_add_epi32(at, _mm256_set1_epi32(w));
    const __m256i next = _mm256_set1_epi32(1);
    const __m256 r00 = _mm256_i32gather_ps(data, at, 4);
    const __m256 r01 = _mm256_i32gather_ps(data, _mm256_add_epi32(at, next), 4);
    const __m256 r10 = _mm256_i32gather_ps(data, below, 4);
    const __m256 r11 = _mm256_i32gather_ps(data, _mm256_add_epi32(below, next), 4);
    const __m256 fxv = _mm256_set_m128(fx[1], fx[0]), fyv = _mm256_set_m128(fy[1], fy[0]);
    const __m256 gx = _mm256_sub_ps(one, fxv), gy = _mm256_sub_ps(one, fyv);
    // (1 - fy) ((1 - fx) r00 + fx r01) + fy ((1 - fx) r10 + fx r11)
    const __m256 top = _mm256_add_ps(_mm256_mul_ps(gx, r00), _mm256_mul_ps(fxv, r01));
    const __m256 bottom = _mm256_add_ps(_mm256_mul_ps(gx, r10), _mm256_mul_ps(fxv, r11));
    _mm256_storeu_ps(v + i, _mm256_add_ps(_mm256_mul_ps(gy, top), _mm256_mul_ps(fyv, bottom)));
  }
  return i;
}
#endif

}  // namespace

Eigen::VectorXf sampleBilinear(const cv::Mat& image, const Eigen::Matrix2Xd& positions,
                               int* outside) {
  Eigen::VectorXf values(positions.cols() * image.channels());
  const int out = sampleBilinearInto(image, positions, 0, positions.cols(), &values);
  if (outside) *outside = out;
  return values;
}

int sampleBilinearInto(const cv::Mat& image, const Eigen::Matrix2Xd& positions, Eigen::Index begin,
                       Eigen::Index end, Eigen::VectorXf* values) {
  if (image.depth() != CV_32F) throw Error("sampleBilinear needs a CV_32F image");
  const int w = image.cols, h = image.rows, C = image.channels();
  const Eigen::Index n = positions.cols();
  if (values->size() != n * C || begin < 0 || end > n)
    throw Error("sampleBilinear: the values do not match the positions");
  float* v = values->data();
  int out = 0;
  const auto scalar = [&](Eigen::Index from, Eigen::Index to) {
    for (Eigen::Index i = from; i < to; ++i) {
      double x = positions(0, i), y = positions(1, i);
      if (!(x >= 0 && y >= 0 && x <= w - 1 && y <= h - 1)) {
        ++out;
        x = std::isfinite(x) ? std::clamp(x, 0.0, w - 1.0) : 0.0;
        y = std::isfinite(y) ? std::clamp(y, 0.0, h - 1.0) : 0.0;
      }
      const int x0 = std::min(static_cast<int>(x), w - 2 < 0 ? 0 : w - 2);
      const int y0 = std::min(static_cast<int>(y), h - 2 < 0 ? 0 : h - 2);
      const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
      const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
      const float* r0 = image.ptr<float>(y0);
      const float* r1 = image.ptr<float>(y1);
      if (C == 1) {  // grey: the loop below for c = 0, without its index arithmetic
        v[i] =
            (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
        continue;
      }
      for (int c = 0; c < C; ++c)
        v[c * n + i] = (1 - fy) * ((1 - fx) * r0[x0 * C + c] + fx * r0[x1 * C + c]) +
                       fy * ((1 - fx) * r1[x0 * C + c] + fx * r1[x1 * C + c]);
    }
  };
#ifdef AAM25D_HAVE_AVX2_KERNELS
  // Grey images: 8 positions per step; a step with a position outside goes through the scalar
  // loop, and the vector steps go on after it.
  if (C == 1 && cpuHasAvx2Fma())
    while (begin + 8 <= end) {
      begin = sampleGreyAvx2(image, positions.data(), begin, end, v);
      const Eigen::Index step_end = std::min(begin + 8, end);
      scalar(begin, step_end);
      begin = step_end;
    }
#endif
  scalar(begin, end);
  return out;
}

Eigen::VectorXf warpToFrame(const cv::Mat& grey, const TextureFrame& frame,
                            const std::vector<Eigen::Vector2d>& image_vertices, int* outside) {
  return sampleBilinear(grey, warpPositions(frame, image_vertices), outside);
}

cv::Mat textureToImage(const TextureFrame& frame, const Eigen::VectorXf& texture, float background,
                       int channel) {
  const int n = frame.pixelCount();
  if (n == 0 || texture.size() % n != 0 || channel < 0 || (channel + 1) * n > texture.size())
    throw Error("texture size does not match the frame");
  cv::Mat img(frame.height, frame.width, CV_32F, cv::Scalar(background));
  for (int i = 0; i < n; ++i)
    img.at<float>(frame.pixels[i].y(), frame.pixels[i].x()) = texture[channel * n + i];
  return img;
}

}  // namespace aam25d
