#include "fitter/internal/basis_kernels.h"

#include <Eigen/Core>
#include <algorithm>
#include <vector>

#include "common/cpu_features.h"

namespace aam25d {
namespace {

using RowMap =
    Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
using VecMap = Eigen::Map<const Eigen::VectorXf>;

void appearanceRowsPortable(const float* basis, int rows, int m, const float* mean,
                            const float* lambda, float* appearance) {
  const RowMap A(basis, rows, m);
  Eigen::Map<Eigen::VectorXf> a(appearance, rows);
  if (mean)
    a = VecMap(mean, rows);
  else
    a.setZero();
  a.noalias() += A * VecMap(lambda, m);
}

#ifdef AAM25D_HAVE_AVX2_KERNELS

// The columns as full 8-lane blocks plus a tail of m mod 8 read through a mask; lambda and the
// projection's accumulator are padded to whole blocks (zeros), so the tail needs no scalar loop.
struct Columns {
  int full;  // columns in whole blocks of 8
  int tail;  // m - full
  __m256i mask;
};

AAM25D_AVX2_FMA Columns columnsOf(int m) {
  Columns c;
  c.full = m / 8 * 8;
  c.tail = m - c.full;
  alignas(32) int lanes[8];
  for (int k = 0; k < 8; ++k) lanes[k] = k < c.tail ? -1 : 0;
  c.mask = _mm256_load_si256(reinterpret_cast<const __m256i*>(lanes));
  return c;
}

std::vector<float> padded(const float* x, int m) {
  std::vector<float> out((m + 7) / 8 * 8 + 8, 0.f);
  std::copy(x, x + m, out.begin());
  return out;
}

// One row at a time, 16 columns per step: for wide bases (over 128 modes), where two rows'
// accumulator updates per step measured slower (150 modes: x1.4).
AAM25D_AVX2_FMA void fusedOneRow(const float* basis, int rows, int m, const float* mean,
                                 const float* l, const float* warped, float* appearance,
                                 float* acc) {
  const Columns c = columnsOf(m);
  for (int i = 0; i < rows; ++i) {
    const float* r = basis + static_cast<long>(i) * m;
    const __m256 w = _mm256_set1_ps(warped[i]);
    __m256 d0 = _mm256_setzero_ps(), d1 = _mm256_setzero_ps();
    int j = 0;
    for (; j + 16 <= c.full; j += 16) {
      const __m256 x0 = _mm256_loadu_ps(r + j), x1 = _mm256_loadu_ps(r + j + 8);
      d0 = _mm256_fmadd_ps(x0, _mm256_loadu_ps(l + j), d0);
      d1 = _mm256_fmadd_ps(x1, _mm256_loadu_ps(l + j + 8), d1);
      _mm256_storeu_ps(acc + j, _mm256_fmadd_ps(x0, w, _mm256_loadu_ps(acc + j)));
      _mm256_storeu_ps(acc + j + 8, _mm256_fmadd_ps(x1, w, _mm256_loadu_ps(acc + j + 8)));
    }
    for (; j < c.full; j += 8) {
      const __m256 x = _mm256_loadu_ps(r + j);
      d0 = _mm256_fmadd_ps(x, _mm256_loadu_ps(l + j), d0);
      _mm256_storeu_ps(acc + j, _mm256_fmadd_ps(x, w, _mm256_loadu_ps(acc + j)));
    }
    if (c.tail) {
      const __m256 x = _mm256_maskload_ps(r + j, c.mask);
      d1 = _mm256_fmadd_ps(x, _mm256_loadu_ps(l + j), d1);
      _mm256_storeu_ps(acc + j, _mm256_fmadd_ps(x, w, _mm256_loadu_ps(acc + j)));
    }
    appearance[i] = (mean ? mean[i] : 0.f) + horizontalSum(_mm256_add_ps(d0, d1));
  }
}

// Two rows per step: each accumulator block is loaded and stored once for both (81 modes:
// x1.15 over one row at a time).
AAM25D_AVX2_FMA void fusedTwoRows(const float* basis, int rows, int m, const float* mean,
                                  const float* l, const float* warped, float* appearance,
                                  float* acc) {
  const Columns c = columnsOf(m);
  int i = 0;
  for (; i + 2 <= rows; i += 2) {
    const float* r0 = basis + static_cast<long>(i) * m;
    const float* r1 = r0 + m;
    const __m256 w0 = _mm256_set1_ps(warped[i]), w1 = _mm256_set1_ps(warped[i + 1]);
    __m256 d0 = _mm256_setzero_ps(), d1 = _mm256_setzero_ps();
    __m256 e0 = _mm256_setzero_ps(), e1 = _mm256_setzero_ps();
    int j = 0;
    for (; j + 16 <= c.full; j += 16) {
      const __m256 la = _mm256_loadu_ps(l + j), lb = _mm256_loadu_ps(l + j + 8);
      const __m256 x0 = _mm256_loadu_ps(r0 + j), x1 = _mm256_loadu_ps(r1 + j);
      const __m256 y0 = _mm256_loadu_ps(r0 + j + 8), y1 = _mm256_loadu_ps(r1 + j + 8);
      d0 = _mm256_fmadd_ps(x0, la, d0);
      d1 = _mm256_fmadd_ps(x1, la, d1);
      e0 = _mm256_fmadd_ps(y0, lb, e0);
      e1 = _mm256_fmadd_ps(y1, lb, e1);
      _mm256_storeu_ps(acc + j,
                       _mm256_fmadd_ps(x1, w1, _mm256_fmadd_ps(x0, w0, _mm256_loadu_ps(acc + j))));
      _mm256_storeu_ps(
          acc + j + 8,
          _mm256_fmadd_ps(y1, w1, _mm256_fmadd_ps(y0, w0, _mm256_loadu_ps(acc + j + 8))));
    }
    for (; j < c.full; j += 8) {
      const __m256 la = _mm256_loadu_ps(l + j);
      const __m256 x0 = _mm256_loadu_ps(r0 + j), x1 = _mm256_loadu_ps(r1 + j);
      d0 = _mm256_fmadd_ps(x0, la, d0);
      d1 = _mm256_fmadd_ps(x1, la, d1);
      _mm256_storeu_ps(acc + j,
                       _mm256_fmadd_ps(x1, w1, _mm256_fmadd_ps(x0, w0, _mm256_loadu_ps(acc + j))));
    }
    if (c.tail) {
      const __m256 la = _mm256_loadu_ps(l + j);
      const __m256 x0 = _mm256_maskload_ps(r0 + j, c.mask), x1 = _mm256_maskload_ps(r1 + j, c.mask);
      e0 = _mm256_fmadd_ps(x0, la, e0);
      e1 = _mm256_fmadd_ps(x1, la, e1);
      _mm256_storeu_ps(acc + j,
                       _mm256_fmadd_ps(x1, w1, _mm256_fmadd_ps(x0, w0, _mm256_loadu_ps(acc + j))));
    }
    appearance[i] = mean[i] + horizontalSum(_mm256_add_ps(d0, e0));
    appearance[i + 1] = mean[i + 1] + horizontalSum(_mm256_add_ps(d1, e1));
  }
  if (i < rows)
    fusedOneRow(basis + static_cast<long>(i) * m, rows - i, m, mean + i, l, warped + i,
                appearance + i, acc);
}

AAM25D_AVX2_FMA void appearanceRowsAvx2(const float* basis, int rows, int m, const float* mean,
                                        const float* l, float* appearance) {
  const Columns c = columnsOf(m);
  for (int i = 0; i < rows; ++i) {
    const float* r = basis + static_cast<long>(i) * m;
    __m256 d0 = _mm256_setzero_ps(), d1 = _mm256_setzero_ps();
    int j = 0;
    for (; j + 16 <= c.full; j += 16) {
      d0 = _mm256_fmadd_ps(_mm256_loadu_ps(r + j), _mm256_loadu_ps(l + j), d0);
      d1 = _mm256_fmadd_ps(_mm256_loadu_ps(r + j + 8), _mm256_loadu_ps(l + j + 8), d1);
    }
    for (; j < c.full; j += 8)
      d0 = _mm256_fmadd_ps(_mm256_loadu_ps(r + j), _mm256_loadu_ps(l + j), d0);
    if (c.tail) d1 = _mm256_fmadd_ps(_mm256_maskload_ps(r + j, c.mask), _mm256_loadu_ps(l + j), d1);
    appearance[i] = (mean ? mean[i] : 0.f) + horizontalSum(_mm256_add_ps(d0, d1));
  }
}

#endif  // AAM25D_HAVE_AVX2_KERNELS

}  // namespace

void appearanceAndProjectionRowsPortable(const float* basis, int rows, int m, const float* mean,
                                         const float* lambda, const float* warped,
                                         float* appearance, float* projection) {
  // Blocks of rows small enough to stay in cache between the two products.
  constexpr int kBlock = 256;
  Eigen::Map<Eigen::VectorXf> acc(projection, m);
  for (int b = 0; b < rows; b += kBlock) {
    const int len = std::min(kBlock, rows - b);
    const float* block = basis + static_cast<long>(b) * m;
    appearanceRowsPortable(block, len, m, mean + b, lambda, appearance + b);
    acc.noalias() += RowMap(block, len, m).transpose() * VecMap(warped + b, len);
  }
}

void appearanceAndProjectionRows(const float* basis, int rows, int m, const float* mean,
                                 const float* lambda, const float* warped, float* appearance,
                                 float* projection) {
#ifdef AAM25D_HAVE_AVX2_KERNELS
  if (cpuHasAvx2Fma() && rows > 0 && m > 0) {
    const std::vector<float> l = padded(lambda, m);
    std::vector<float> acc(l.size(), 0.f);
    if (m <= 128)
      fusedTwoRows(basis, rows, m, mean, l.data(), warped, appearance, acc.data());
    else
      fusedOneRow(basis, rows, m, mean, l.data(), warped, appearance, acc.data());
    for (int j = 0; j < m; ++j) projection[j] += acc[j];
    return;
  }
#endif
  appearanceAndProjectionRowsPortable(basis, rows, m, mean, lambda, warped, appearance, projection);
}

void appearanceRows(const float* basis, int rows, int m, const float* mean, const float* lambda,
                    float* appearance) {
#ifdef AAM25D_HAVE_AVX2_KERNELS
  if (cpuHasAvx2Fma() && rows > 0 && m > 0) {
    const std::vector<float> l = padded(lambda, m);
    appearanceRowsAvx2(basis, rows, m, mean, l.data(), appearance);
    return;
  }
#endif
  appearanceRowsPortable(basis, rows, m, mean, lambda, appearance);
}

}  // namespace aam25d
