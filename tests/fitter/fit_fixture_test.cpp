#include "fit_fixture.h"

#include <gtest/gtest.h>

namespace aam25d {
namespace {

// Builds the shared model (ctest runs this first, as the fit_model fixture).
TEST(FitFixture, Builds) {
  const Model& m = test::fitFixtureModel();
  EXPECT_EQ(m.landmark_count, 68);
  EXPECT_FALSE(m.appearance.empty());
  EXPECT_GE(m.appearance.modeCount(), 3);
}

}  // namespace
}  // namespace aam25d
