#include "fitter/initial_estimate.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "fit_fixture.h"

namespace aam25d {
namespace {

bool sameBytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

// An 8-bit grey capture: the detector equalises its own copy; the caller's image, which the
// README's detectInitialEstimate-then-fit sequence fits next, stays as it was, byte for byte.
TEST(FaceDetector, LeavesAnEightBitGreyImageUnchanged) {
  const std::vector<std::string> images = test::fitFixtureCamera1Images();
  ASSERT_FALSE(images.empty());
  const cv::Mat image = cv::imread(images[0], cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(image.type(), CV_8UC1);
  const cv::Mat before = image.clone();
  const FaceDetector detector;
  detector.detect(image);
  EXPECT_TRUE(sameBytes(image, before)) << "detect changed the caller's image";
  detectInitialEstimate(test::fitFixtureModel(), detector, image);
  EXPECT_TRUE(sameBytes(image, before)) << "detectInitialEstimate changed the caller's image";
}

// The same with a narrow-histogram image the equalisation would stretch (no face in it).
TEST(FaceDetector, LeavesAGradientImageUnchanged) {
  cv::Mat image(120, 160, CV_8UC1);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) image.at<uint8_t>(y, x) = uint8_t(100 + (x + y) % 40);
  const cv::Mat before = image.clone();
  EXPECT_TRUE(FaceDetector().detect(image).empty());
  EXPECT_TRUE(sameBytes(image, before)) << "detect changed the caller's image";
}

}  // namespace
}  // namespace aam25d
