#include "common/statistics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace aam25d {
namespace {

TEST(Median, OddCountIsTheMiddleValue) { EXPECT_EQ(median({5, 1, 4, 2, 3}), 3.0); }

TEST(Median, EvenCountIsTheMeanOfTheTwoMiddleValues) {
  EXPECT_EQ(median({4, 1, 3, 2}), 2.5);
  EXPECT_EQ(median({7, -1}), 3.0);
  EXPECT_EQ(median({2, 2, 9, 2}), 2.0);
}

TEST(Median, NoValuesIsNaN) { EXPECT_TRUE(std::isnan(median({}))); }

}  // namespace
}  // namespace aam25d
