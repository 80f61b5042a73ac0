#pragma once
// Run-time CPU checks for the hand-vectorised kernels: the library is built for the baseline
// x86-64 so that its binaries run anywhere, and the kernels compiled for AVX2 and FMA
// (__attribute__((target))) run only where the CPU has them. AAM25D_PORTABLE_KERNELS=1 in the
// environment runs the portable code everywhere (the tests run both).
#include <cstdlib>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define AAM25D_HAVE_AVX2_KERNELS 1
#define AAM25D_AVX2_FMA __attribute__((target("avx2,fma")))
// Without FMA: the compiler contracts a * b + c into one rounding where FMA is enabled, so code
// that must round as the baseline build does (bit for bit) is compiled for AVX2 alone.
#define AAM25D_AVX2_ONLY __attribute__((target("avx2")))
#include <immintrin.h>
#endif

namespace aam25d {

#ifdef AAM25D_HAVE_AVX2_KERNELS
inline bool cpuHasAvx2Fma() {
  static const bool has = !std::getenv("AAM25D_PORTABLE_KERNELS") &&
                          __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}

// The sum of an 8-lane register's lanes.
AAM25D_AVX2_FMA inline float horizontalSum(__m256 v) {
  __m128 h = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  h = _mm_hadd_ps(h, h);
  h = _mm_hadd_ps(h, h);
  return _mm_cvtss_f32(h);
}
#else
inline bool cpuHasAvx2Fma() { return false; }
#endif

}  // namespace aam25d
