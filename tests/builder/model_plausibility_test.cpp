#include "builder/model_plausibility.h"

#include <gtest/gtest.h>

#include "common/model_file.h"
#include "test_data.h"

namespace aam25d {
namespace {

Model threePointModel(double depth) {
  Model m;
  m.landmark_count = 3;
  m.pdm.s0 = Eigen::VectorXd::Zero(9);
  m.pdm.s0 << -30, 30, 0, 0, 0, 40, 0, 0, 10;
  m.base_pose.t = Eigen::Vector3d(0, 0, depth);
  return m;
}

TEST(ModelPlausibility, AcceptsAFaceAtArmsLength) {
  EXPECT_EQ(implausibleFaceReason(threePointModel(600)), "");
}

TEST(ModelPlausibility, RefusesAFaceKilometresAway) {
  EXPECT_NE(implausibleFaceReason(threePointModel(1.6e6)).find("degenerate"), std::string::npos);
  EXPECT_NE(implausibleFaceReason(threePointModel(-500)).find("degenerate"), std::string::npos);
}

}  // namespace
}  // namespace aam25d
