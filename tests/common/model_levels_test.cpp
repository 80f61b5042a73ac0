#include "common/model_levels.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace aam25d {
namespace {

Model twoLevelModel() {
  Model m;
  m.pdm.s0 = Eigen::VectorXd::LinSpaced(9, -30, 30);
  m.pdm.phi = Eigen::MatrixXd::Identity(9, 4);
  m.pdm.variances = Eigen::Vector4d(16, 9, 4, 1);
  m.base_mesh.width = 10;
  m.appearance.mean = Eigen::VectorXd::Constant(40, 100);
  CoarseLevel l;
  l.shape_modes = 2;
  l.image_blur = 1.5;
  l.base_mesh.width = 4;
  l.appearance.mean = Eigen::VectorXd::Constant(8, 90);
  m.coarse_levels.push_back(l);
  return m;
}

TEST(ModelLevels, ALevelHasItsOwnAppearanceAndTheLeadingShapeModes) {
  const Model m = twoLevelModel();
  ASSERT_EQ(levelCount(m), 2);
  const Model coarse = levelModel(m, 0);
  EXPECT_EQ(coarse.base_mesh.width, 4);
  EXPECT_EQ(coarse.appearance.mean.size(), 8);
  EXPECT_EQ(coarse.pdm.modeCount(), 2);
  EXPECT_EQ(coarse.pdm.phi, m.pdm.phi.leftCols(2));
  EXPECT_EQ(coarse.pdm.variances, Eigen::Vector2d(16, 9));
  EXPECT_EQ(coarse.pdm.s0, m.pdm.s0);
  EXPECT_TRUE(coarse.coarse_levels.empty());
  const Model finest = levelModel(m, 1);
  EXPECT_EQ(finest.base_mesh.width, 10);
  EXPECT_EQ(finest.pdm.modeCount(), 4);
  EXPECT_TRUE(finest.coarse_levels.empty());
  EXPECT_THROW(levelModel(m, 2), Error);
  EXPECT_THROW(levelModel(m, -1), Error);
}

TEST(ModelLevels, TheBlurGrowsWithTheSampleSpacing) {
  EXPECT_EQ(levelImageBlur(1.0), 0.0);
  EXPECT_EQ(levelImageBlur(2.0), 0.0);  // a frame finer than the image needs none
  // A frame pixel every 4 camera pixels: half of that spacing, less the image's own half pixel.
  EXPECT_NEAR(levelImageBlur(0.25), 0.5 * std::sqrt(15.0), 1e-12);
  EXPECT_GT(levelImageBlur(0.1), levelImageBlur(0.25));
  EXPECT_THROW(levelImageBlur(0), Error);
}

TEST(ModelLevels, TheLevelImageRemovesWhatTheFrameCannotSample) {
  // A checkerboard of 2-pixel period: a frame sampling every 4 pixels would alias it.
  cv::Mat grey(64, 64, CV_32F);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) grey.at<float>(y, x) = ((x + y) % 2) ? 200.f : 50.f;
  const cv::Mat same = levelImage(grey, 0);
  EXPECT_EQ(same.data, grey.data);  // sigma 0: the image itself, no copy
  const cv::Mat smooth = levelImage(grey, levelImageBlur(0.25));
  double lo = 0, hi = 0;
  cv::minMaxLoc(smooth(cv::Rect(8, 8, 48, 48)), &lo, &hi);
  EXPECT_NEAR(lo, 125, 1.0);
  EXPECT_NEAR(hi, 125, 1.0);
  // A smooth ramp passes: the mean grey and the gradient stay.
  cv::Mat ramp(64, 64, CV_32F);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) ramp.at<float>(y, x) = 2.f * x;
  const cv::Mat r = levelImage(ramp, 1.9);
  EXPECT_NEAR(r.at<float>(32, 32), 64.f, 1e-3);
  EXPECT_NEAR(r.at<float>(32, 33) - r.at<float>(32, 31), 4.f, 1e-3);
}

}  // namespace
}  // namespace aam25d
