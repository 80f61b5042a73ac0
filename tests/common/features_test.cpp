// The feature images of known inputs (ramps, steps, flat regions) have the values their
// definitions give; the layout of a warped multi-channel texture is channel-major.
#include "common/features.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/warp.h"

namespace aam25d {
namespace {

// I(x, y) = a x + b y + 100 on a w x h float image.
cv::Mat ramp(double a, double b, int w = 60, int h = 50) {
  cv::Mat img(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at<float>(y, x) = static_cast<float>(a * x + b * y + 100);
  return img;
}

TEST(Features, NamesChannelsAndParsing) {
  EXPECT_EQ(featureChannels(FeatureType::kGrey), 1);
  EXPECT_EQ(featureChannels(FeatureType::kIgo), 2);
  EXPECT_EQ(featureChannels(FeatureType::kDsift), 8);
  for (FeatureType t : {FeatureType::kGrey, FeatureType::kIgo, FeatureType::kDsift})
    EXPECT_EQ(featureTypeNamed(featureName(t)), t);
  EXPECT_FALSE(featureTypeNamed("hog").has_value());
  EXPECT_FALSE(featureTypeNamed("IGO").has_value());
  EXPECT_FALSE(featureTypeNamed("").has_value());
}

TEST(Features, GreyIsTheImageItself) {
  const cv::Mat img = ramp(1, 2);
  const cv::Mat f = featureImage(img, FeatureType::kGrey);
  EXPECT_EQ(f.data, img.data);
  EXPECT_THROW(featureImage(cv::Mat(4, 4, CV_8U, cv::Scalar(1)), FeatureType::kIgo), Error);
}

// A ramp of slope (3, -4) grey levels per pixel: the gradient's direction (0.6, -0.8) away from
// the border (where the replicated border bends the smoothed ramp).
TEST(Features, IgoOfARampIsItsDirection) {
  const cv::Mat f = featureImage(ramp(3, -4), FeatureType::kIgo);
  ASSERT_EQ(f.type(), CV_32FC2);
  for (int y = 6; y < f.rows - 6; ++y)
    for (int x = 6; x < f.cols - 6; ++x) {
      const cv::Vec2f v = f.at<cv::Vec2f>(y, x);
      ASSERT_NEAR(v[0], 0.6f, 1e-5) << x << "," << y;
      ASSERT_NEAR(v[1], -0.8f, 1e-5) << x << "," << y;
    }
  // The same direction whatever the contrast or brightness: a gain-and-offset invariant.
  const cv::Mat g = featureImage(ramp(0.03, -0.04) * 7 + 20, FeatureType::kIgo);
  EXPECT_NEAR(g.at<cv::Vec2f>(20, 20)[0], 0.6f, 1e-4);
  EXPECT_NEAR(g.at<cv::Vec2f>(20, 20)[1], -0.8f, 1e-4);
}

TEST(Features, FlatRegionsAreZero) {
  const cv::Mat flat(30, 40, CV_32F, cv::Scalar(128));
  for (FeatureType t : {FeatureType::kIgo, FeatureType::kDsift}) {
    const cv::Mat f = featureImage(flat, t);
    EXPECT_EQ(f.channels(), featureChannels(t));
    EXPECT_EQ(cv::norm(f, cv::NORM_INF), 0.0) << featureName(t);
  }
}

// A vertical step of 100 grey levels between columns 29 and 30: the gradient points along +x,
// angle 0, so dense SIFT puts everything into bin 0 (soft assignment gives its neighbours
// nothing); columns 29 and 30 have 50 grey levels per pixel, pooled to about 19 by the cell's
// Gaussian, far above the normalisation floor of 1, so the bin is close to 1. Far from the
// step nothing is left.
TEST(Features, DsiftOfAStepFillsOneBin) {
  cv::Mat step(40, 60, CV_32F, cv::Scalar(50));
  step.colRange(30, 60).setTo(150);
  const cv::Mat f = featureImage(step, FeatureType::kDsift);
  ASSERT_EQ(f.channels(), 8);
  const float* v = f.ptr<float>(20) + 29 * 8;
  EXPECT_GT(v[0], 0.99f);
  for (int k = 1; k < 8; ++k) EXPECT_EQ(v[k], 0.f) << k;
  EXPECT_LT(f.ptr<float>(20)[5 * 8], 1e-6f);  // 25 columns away: beyond the cell
  // IGO at the step: (1, 0).
  const cv::Mat g = featureImage(step, FeatureType::kIgo);
  EXPECT_NEAR(g.at<cv::Vec2f>(20, 29)[0], 1.f, 1e-6);
  EXPECT_NEAR(g.at<cv::Vec2f>(20, 29)[1], 0.f, 1e-6);
}

// A ramp whose gradient points at 100 degrees lies between the bins at 90 and 135 degrees:
// linear soft assignment gives them 1 - 10/45 and 10/45 of the magnitude, and pooling a
// uniform field keeps the ratio; the vector has unit length up to the floor.
TEST(Features, DsiftSoftAssignsBetweenNeighbouringBins) {
  const double a = 100 * M_PI / 180;
  const cv::Mat f =
      featureImage(ramp(20 * std::cos(a), 20 * std::sin(a), 80, 80), FeatureType::kDsift);
  const float* v = f.ptr<float>(40) + 40 * 8;
  EXPECT_NEAR(v[2] / v[3], (35.0 / 45) / (10.0 / 45), 1e-3);
  double norm = 0;
  for (int k = 0; k < 8; ++k) {
    if (k != 2 && k != 3) {
      EXPECT_EQ(v[k], 0.f) << k;
    }
    norm += v[k] * v[k];
  }
  const double pooled = 20 * std::hypot(35.0 / 45, 10.0 / 45);  // the two bins' length
  EXPECT_NEAR(std::sqrt(norm), pooled / std::sqrt(pooled * pooled + 1), 1e-4);
}

// sampleBilinear over C channels: entry c N + i is channel c at position i, each channel
// interpolated as a grey image would be; `outside` counts positions, not values.
TEST(Features, MultiChannelSamplesAreChannelMajor) {
  std::vector<cv::Mat> planes = {ramp(1, 0, 10, 8), ramp(0, 2, 10, 8), ramp(-1, 1, 10, 8)};
  cv::Mat img;
  cv::merge(planes, img);
  Eigen::Matrix2Xd pos(2, 3);
  pos << 2.5, 7.25, 20, 3.5, 1.0, 4;
  int outside = 0;
  const Eigen::VectorXf v = sampleBilinear(img, pos, &outside);
  ASSERT_EQ(v.size(), 9);
  EXPECT_EQ(outside, 1);
  for (int c = 0; c < 3; ++c) {
    const Eigen::VectorXf one = sampleBilinear(planes[c], pos);
    for (int i = 0; i < 3; ++i) EXPECT_FLOAT_EQ(v[c * 3 + i], one[i]) << c << " " << i;
  }
  EXPECT_FLOAT_EQ(v[0], 102.5f);
  EXPECT_FLOAT_EQ(v[3 + 1], 102.f);
}

}  // namespace
}  // namespace aam25d
