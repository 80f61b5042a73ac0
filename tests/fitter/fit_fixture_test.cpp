#include "fit_fixture.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "common/model_file.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

// Builds the shared model (ctest runs this first, as the fit_model fixture).
TEST(FitFixture, Builds) {
  const Model& m = test::fitFixtureModel();
  EXPECT_EQ(m.landmark_count, 68);
  EXPECT_FALSE(m.appearance.empty());
  EXPECT_GE(m.appearance.modeCount(), 3);
}

// The leave-persons-out choice of the prior weight (builder/prior_selection.h) is deterministic:
// the same captures built again store the same weight, to the last bit.
TEST(FitFixture, PriorWeightSelectionIsDeterministic) {
  if (test::quickMode()) GTEST_SKIP() << "a second build of the fixture (Release runs only)";
  const Model& first = test::fitFixtureModel();
  ASSERT_TRUE(first.prior_weight.has_value());
  const std::string dir = fs::path(test::fitFixtureModelPath()).parent_path().string();
  const std::string scratch = test::makeScratchDir("fixture-again");
  std::string out;
  const std::string q = "'";
  ASSERT_EQ(test::runCommand(q + test::toolPath("aam25d-build") + q + " --stereo " + q + dir +
                                 "/cap/faces/cam1" + q + " " + q + dir + "/cap/faces/cam2" + q +
                                 " --calib " + q + dir + "/cap/rig_truth.yml" + q + " -o " + q +
                                 scratch + "/again.aam25d" + q,
                             &out),
            0)
      << out;
  const Model again = loadModel(scratch + "/again.aam25d");
  ASSERT_TRUE(again.prior_weight.has_value());
  EXPECT_EQ(*again.prior_weight, *first.prior_weight);
  EXPECT_NE(out.find("prior weight: "), std::string::npos) << out;
  fs::remove_all(scratch);
}

}  // namespace
}  // namespace aam25d
