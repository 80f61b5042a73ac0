#pragma once
// Splitting a per-pixel loop into contiguous chunks over a few threads (OpenMP when built with
// it). Chunks are deterministic for a given thread count, so results do not depend on timing.
#include <algorithm>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace aam25d {

// Threads a fit uses for `threads` (0 = all cores).
inline int effectiveThreads(int threads) {
#ifdef _OPENMP
  return threads <= 0 ? omp_get_num_procs() : threads;
#else
  (void)threads;
  return 1;
#endif
}

// Number of chunks parallelChunks makes: one per thread, fewer for tiny loops.
inline int chunkCount(int threads, int n) {
  return std::max(1, std::min(effectiveThreads(threads), n / 4096 + 1));
}

// fn(chunk, begin, end) over [0, n) in chunkCount(threads, n) contiguous pieces.
template <typename Fn>
void parallelChunks(int threads, int n, Fn&& fn) {
  const int chunks = chunkCount(threads, n);
  if (chunks == 1) {
    fn(0, 0, n);
    return;
  }
#ifdef _OPENMP
#pragma omp parallel for num_threads(chunks) schedule(static, 1)
#endif
  for (int c = 0; c < chunks; ++c) {
    const long begin = static_cast<long>(n) * c / chunks;
    const long end = static_cast<long>(n) * (c + 1) / chunks;
    fn(c, static_cast<int>(begin), static_cast<int>(end));
  }
}

}  // namespace aam25d
