// The basis kernels against a double-precision reference, for every column tail (m mod 8), for
// an odd number of rows (the two-row kernel's last row) and for the widths on both sides of the
// one-row / two-row switch; the vectorised path where the CPU has it and the portable path.
#include "fitter/internal/basis_kernels.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <vector>

namespace aam25d {
namespace {

struct Case {
  std::vector<float> basis, mean, lambda, warped;
  int rows, m;
};

Case randomCase(int rows, int m, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0, 1);
  Case c{{}, {}, {}, {}, rows, m};
  for (long k = 0; k < static_cast<long>(rows) * m; ++k) c.basis.push_back(g(rng));
  for (int i = 0; i < rows; ++i) c.mean.push_back(g(rng) * 50);
  for (int j = 0; j < m; ++j) c.lambda.push_back(g(rng) * 10);
  for (int i = 0; i < rows; ++i) c.warped.push_back(g(rng) * 30);
  return c;
}

// Exact sums in double; the kernels' float sums differ by rounding, relative to the magnitude
// of the terms summed.
void expectProducts(const Case& c, const std::vector<float>& appearance,
                    const std::vector<float>& projection) {
  for (int i = 0; i < c.rows; ++i) {
    double dot = 0, scale = 0;
    for (int j = 0; j < c.m; ++j) {
      dot += double(c.basis[static_cast<long>(i) * c.m + j]) * c.lambda[j];
      scale += std::abs(double(c.basis[static_cast<long>(i) * c.m + j]) * c.lambda[j]);
    }
    ASSERT_NEAR(appearance[i], c.mean[i] + dot, 1e-5 * (scale + std::abs(c.mean[i])))
        << "row " << i << " of " << c.rows << ", m = " << c.m;
  }
  for (int j = 0; j < c.m; ++j) {
    double sum = 0, scale = 0;
    for (int i = 0; i < c.rows; ++i) {
      sum += double(c.basis[static_cast<long>(i) * c.m + j]) * c.warped[i];
      scale += std::abs(double(c.basis[static_cast<long>(i) * c.m + j]) * c.warped[i]);
    }
    // projection started at 1: the kernels accumulate into it.
    ASSERT_NEAR(projection[j], 1.0 + sum, 1e-5 * (scale + 1)) << "column " << j << ", m = " << c.m;
  }
}

class BasisKernels : public ::testing::TestWithParam<int> {};

TEST_P(BasisKernels, BothProductsMatchTheExactSums) {
  const int m = GetParam();
  for (int rows : {1, 2, 7, 64, 257}) {
    const Case c = randomCase(rows, m, 11 * rows + m);
    std::vector<float> appearance(rows, -1.f), projection(m, 1.f);
    appearanceAndProjectionRows(c.basis.data(), rows, m, c.mean.data(), c.lambda.data(),
                                c.warped.data(), appearance.data(), projection.data());
    expectProducts(c, appearance, projection);

    std::vector<float> portable(rows, -1.f), portable_projection(m, 1.f);
    appearanceAndProjectionRowsPortable(c.basis.data(), rows, m, c.mean.data(), c.lambda.data(),
                                        c.warped.data(), portable.data(),
                                        portable_projection.data());
    expectProducts(c, portable, portable_projection);

    std::vector<float> alone(rows, -1.f);
    appearanceRows(c.basis.data(), rows, m, c.mean.data(), c.lambda.data(), alone.data());
    for (int i = 0; i < rows; ++i) ASSERT_FLOAT_EQ(alone[i], appearance[i]) << "row " << i;
  }
}

// Every tail 0..7 at small widths, both sides of 16-column steps, and both kernels' widths
// (the switch is at 128 columns).
INSTANTIATE_TEST_SUITE_P(Widths, BasisKernels,
                         ::testing::Values(1, 3, 7, 8, 9, 15, 16, 17, 23, 31, 33, 81, 128, 129, 150,
                                           300));

TEST(BasisKernels, NoRowsLeaveTheProjectionAsItWas) {
  std::vector<float> projection(5, 2.f);
  const std::vector<float> lambda(5, 1.f);
  appearanceAndProjectionRows(nullptr, 0, 5, nullptr, lambda.data(), nullptr, nullptr,
                              projection.data());
  for (float p : projection) EXPECT_EQ(p, 2.f);
}

}  // namespace
}  // namespace aam25d
