#include "builder/training_fits.h"

#include <gtest/gtest.h>

namespace aam25d {
namespace {

// The stored per-pixel threshold is constant * 1.4826 * the median |E(x)| over the fits: for an
// even number of fits the mean of the two middle values (common/statistics.h), not the upper one.
TEST(TalwarThresholds, MedianOfTheFitsResidualsPerPixel) {
  TrainingFitOptions options;
  options.talwar_constant = 2.0;
  options.min_sigma = 0.5;
  const Eigen::VectorXd sigma = talwarThresholds({{3, 1, 2}, {4, 1, 3, 2}, {0.1f, 0.1f}}, options);
  ASSERT_EQ(sigma.size(), 3);
  EXPECT_NEAR(sigma[0], 2.0 * 1.4826 * 2.0, 1e-6);  // odd count: the middle value
  EXPECT_NEAR(sigma[1], 2.0 * 1.4826 * 2.5, 1e-6);  // even count: (2 + 3) / 2
  EXPECT_DOUBLE_EQ(sigma[2], 0.5);                  // the floor
}

}  // namespace
}  // namespace aam25d
