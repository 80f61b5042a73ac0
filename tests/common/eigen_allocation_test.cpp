// Eigen's heap allocation agrees with the prebuilt libraries the project links (Debian's
// libceres.a, OpenCV): their Eigen code allocates with plain malloc and frees with plain free,
// so ours must too, in every build. Under -fsanitize=address Eigen would otherwise allocate by
// hand (the malloc'd pointer stored before the block), and a block allocated on one side and
// freed on the other is a heap error (the sanitized build's heap-buffer-overflow in
// readSyntheticCaptureTruth; CMakeLists.txt, AAM25D_SANITIZER_DEFINES).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstdint>
#include <cstdlib>
#include <vector>

namespace aam25d {
namespace {

TEST(EigenAllocation, IsPlainMallocAsInThePrebuiltLibraries) {
  EXPECT_EQ(EIGEN_MALLOC_ALREADY_ALIGNED, 1);
  // A block of Eigen's freed as an uninstrumented library's Eigen frees it, and the reverse: a
  // hand-made allocation would make the sanitizer abort here.
  void* eigen_block = Eigen::internal::aligned_malloc(40);
  std::free(eigen_block);
  void* plain_block = std::malloc(40);
  Eigen::internal::aligned_free(plain_block);
  // A VectorXd handed across: allocated by Eigen, its storage released by free().
  Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(5, 0, 1);
  EXPECT_DOUBLE_EQ(v.sum(), 2.5);
}

// Plain malloc suffices only while it is aligned as Eigen needs (16 bytes without AVX).
TEST(EigenAllocation, MallocIsAlignedAsEigenNeeds) {
  EXPECT_LE(EIGEN_DEFAULT_ALIGN_BYTES, 16);
  std::vector<void*> blocks;
  for (size_t size = 1; size <= 512; size += 7) blocks.push_back(std::malloc(size));
  for (void* b : blocks) {
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(b) % 16, 0u) << b;
    std::free(b);
  }
}

}  // namespace
}  // namespace aam25d
