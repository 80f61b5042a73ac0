#include "fitter/internal/vertex_terms.h"

#include <algorithm>

#include "common/error.h"
#include "common/cpu_features.h"
#include "fitter/internal/parallel.h"

namespace aam25d {
namespace {

// Every channel of a pixel shares its triangle and barycentric weights w, so the pixel's 6 x 6
// block is (w w^T) (x) G with G = sum_c rho_c g_c g_c^T (2 x 2), and its 6-vector w (x) sum_c
// rho_c e_c g_c: the channels sum into 5 numbers before the one Kronecker update (dense SIFT's
// 8 channels: a third of the operations of one rank-1 update per channel). Both factors are
// symmetric, so a triangle sums the 6 distinct w_j w_k times the 3 distinct entries of G (18
// numbers, not the 36 of the block) and expands them into the block once, at the end.
constexpr int kSums = 24;  // 18 of wwg: pair q of (00, 01, 02, 11, 12, 22) times (xx, xy, yy);
                           // 6 of wr: w_j (rx, ry)

// The 5 channel sums of each pixel of a chunk, as arrays.
struct PixelSums {
  std::vector<float> gxx, gxy, gyy, rx, ry;
};

PixelSums pixelSums(const Eigen::Matrix2Xf& gradient, const Eigen::VectorXf& error,
                    const Eigen::VectorXf* weights, int n, int channels, int begin, int end) {
  const int len = end - begin;
  PixelSums s{std::vector<float>(len), std::vector<float>(len), std::vector<float>(len),
              std::vector<float>(len), std::vector<float>(len)};
  if (channels == 1 && !weights) {  // grey, unweighted: the ESFA and SFA case, vectorisable
    const float* gr = gradient.data() + 2 * static_cast<Eigen::Index>(begin);
    const float* er = error.data() + begin;
    for (int k = 0; k < len; ++k) {
      const float gx = gr[2 * k], gy = gr[2 * k + 1];
      s.gxx[k] = gx * gx;
      s.gxy[k] = gx * gy;
      s.gyy[k] = gy * gy;
      s.rx[k] = er[k] * gx;
      s.ry[k] = er[k] * gy;
    }
    return s;
  }
  for (int k = 0; k < len; ++k) {
    float gxx = 0, gxy = 0, gyy = 0, rx = 0, ry = 0;
    for (int c = 0; c < channels; ++c) {
      const Eigen::Index i = static_cast<Eigen::Index>(c) * n + begin + k;
      const float rho = weights ? (*weights)[i] : 1.f;
      if (rho == 0.f) continue;
      const float gx = gradient(0, i), gy = gradient(1, i), re = rho * error[i];
      gxx += rho * gx * gx;
      gxy += rho * gx * gy;
      gyy += rho * gy * gy;
      rx += re * gx;
      ry += re * gy;
    }
    s.gxx[k] = gxx;
    s.gxy[k] = gxy;
    s.gyy[k] = gyy;
    s.rx[k] = rx;
    s.ry[k] = ry;
  }
  return s;
}

// Adds pixels [b, e) of one run to `out`; w* indexed by pixel, g* by pixel - offset.
void sumRunPortable(const PixelRuns& runs, const PixelSums& g, int offset, int b, int e,
                    float* out) {
  for (int i = b; i < e; ++i) {
    const int k = i - offset;
    const float w[3] = {runs.w0[i], runs.w1[i], runs.w2[i]};
    const float ww[6] = {w[0] * w[0], w[0] * w[1], w[0] * w[2],
                         w[1] * w[1], w[1] * w[2], w[2] * w[2]};
    const float gg[3] = {g.gxx[k], g.gxy[k], g.gyy[k]};
    for (int q = 0; q < 6; ++q)
      for (int c = 0; c < 3; ++c) out[3 * q + c] += ww[q] * gg[c];
    for (int j = 0; j < 3; ++j) {
      out[18 + 2 * j] += w[j] * g.rx[k];
      out[18 + 2 * j + 1] += w[j] * g.ry[k];
    }
  }
}

#ifdef AAM25D_HAVE_AVX2_KERNELS
AAM25D_AVX2_FMA inline __m256 masked(const std::vector<float>& x, int at, __m256i mask) {
  return _mm256_maskload_ps(x.data() + at, mask);
}

// The same, 8 pixels per step in 24 lane-wise sums; the last step reads its e - b mod 8 pixels
// through a mask (the other lanes are zero and add nothing).
AAM25D_AVX2_FMA void sumRunAvx2(const PixelRuns& runs, const PixelSums& g, int offset, int b, int e,
                                float* out) {
  __m256 s[kSums];
  for (__m256& v : s) v = _mm256_setzero_ps();
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (int i = b; i < e; i += 8) {
    const int k = i - offset;
    const __m256i mask = _mm256_cmpgt_epi32(_mm256_set1_epi32(e - i), lane);
    const __m256 w[3] = {masked(runs.w0, i, mask), masked(runs.w1, i, mask),
                         masked(runs.w2, i, mask)};
    const __m256 gg[3] = {masked(g.gxx, k, mask), masked(g.gxy, k, mask), masked(g.gyy, k, mask)};
    const __m256 ww[6] = {_mm256_mul_ps(w[0], w[0]), _mm256_mul_ps(w[0], w[1]),
                          _mm256_mul_ps(w[0], w[2]), _mm256_mul_ps(w[1], w[1]),
                          _mm256_mul_ps(w[1], w[2]), _mm256_mul_ps(w[2], w[2])};
    for (int q = 0; q < 6; ++q)
      for (int c = 0; c < 3; ++c) s[3 * q + c] = _mm256_fmadd_ps(ww[q], gg[c], s[3 * q + c]);
    const __m256 rx = masked(g.rx, k, mask), ry = masked(g.ry, k, mask);
    for (int j = 0; j < 3; ++j) {
      s[18 + 2 * j] = _mm256_fmadd_ps(w[j], rx, s[18 + 2 * j]);
      s[18 + 2 * j + 1] = _mm256_fmadd_ps(w[j], ry, s[18 + 2 * j + 1]);
    }
  }
  for (int q = 0; q < kSums; ++q) out[q] += horizontalSum(s[q]);
}
#endif

void sumRun(const PixelRuns& runs, const PixelSums& g, int offset, int b, int e, float* out) {
#ifdef AAM25D_HAVE_AVX2_KERNELS
  if (cpuHasAvx2Fma()) return sumRunAvx2(runs, g, offset, b, e, out);
#endif
  sumRunPortable(runs, g, offset, b, e, out);
}

}  // namespace

PixelRuns pixelRunsOf(const TextureFrame& frame) {
  PixelRuns r;
  const int n = frame.pixelCount();
  for (int i = 0; i < n; ++i)
    if (i == 0 || frame.pixel_triangle[i] != frame.pixel_triangle[i - 1]) {
      r.begin.push_back(i);
      r.triangle.push_back(frame.pixel_triangle[i]);
    }
  r.begin.push_back(n);
  r.w0.resize(n);
  r.w1.resize(n);
  r.w2.resize(n);
  for (int i = 0; i < n; ++i) {
    r.w0[i] = static_cast<float>(frame.weights(0, i));
    r.w1[i] = static_cast<float>(frame.weights(1, i));
    r.w2[i] = static_cast<float>(frame.weights(2, i));
  }
  return r;
}

VertexTerms vertexTerms(const TextureFrame& frame, const PixelRuns& runs,
                        const Eigen::Matrix2Xf& gradient, const Eigen::VectorXf& error,
                        const Eigen::VectorXf* weights, int threads) {
  const int n = frame.pixelCount();
  const int channels = n ? static_cast<int>(error.size() / n) : 0;
  if (n == 0 || error.size() != static_cast<Eigen::Index>(channels) * n ||
      gradient.cols() != error.size() || (weights && weights->size() != error.size()))
    throw Error("vertexTerms: the error, gradient and weights do not match the frame");
  if (static_cast<int>(runs.w0.size()) != n || runs.begin.empty() || runs.begin.back() != n)
    throw Error("vertexTerms: the pixel runs are not this frame's");
  const int T = static_cast<int>(frame.triangles.size());
  const int chunks = chunkCount(threads, n);
  std::vector<std::vector<float>> sums(chunks, std::vector<float>(static_cast<size_t>(T) * kSums));
  parallelChunks(threads, n, [&](int chunk, int begin, int end) {
    const PixelSums g = pixelSums(gradient, error, weights, n, channels, begin, end);
    // The first run reaching into the chunk, then each run clipped to it.
    int r = static_cast<int>(std::upper_bound(runs.begin.begin(), runs.begin.end(), begin) -
                             runs.begin.begin()) -
            1;
    for (; r + 1 < static_cast<int>(runs.begin.size()) && runs.begin[r] < end; ++r) {
      const int b = std::max(begin, runs.begin[r]), e = std::min(end, runs.begin[r + 1]);
      sumRun(runs, g, begin, b, e, &sums[chunk][static_cast<size_t>(runs.triangle[r]) * kSums]);
    }
  });
  // The pair index of (j, k) in wwg.
  constexpr int kPair[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
  const int v = static_cast<int>(frame.vertices.size());
  VertexTerms out{Eigen::MatrixXd::Zero(2 * v, 2 * v), Eigen::VectorXd::Zero(2 * v)};
  for (int c = 0; c < chunks; ++c)
    for (int t = 0; t < T; ++t) {
      const Eigen::Vector3i& tri = frame.triangles[t];
      const float* ts = &sums[c][static_cast<size_t>(t) * kSums];
      for (int j = 0; j < 3; ++j) {
        out.BtWE[2 * tri[j]] += ts[18 + 2 * j];
        out.BtWE[2 * tri[j] + 1] += ts[18 + 2 * j + 1];
        for (int k = 0; k < 3; ++k) {
          const float* g = ts + 3 * kPair[j][k];
          out.BtWB(2 * tri[j], 2 * tri[k]) += g[0];
          out.BtWB(2 * tri[j], 2 * tri[k] + 1) += g[1];
          out.BtWB(2 * tri[j] + 1, 2 * tri[k]) += g[1];
          out.BtWB(2 * tri[j] + 1, 2 * tri[k] + 1) += g[2];
        }
      }
    }
  return out;
}

}  // namespace aam25d
