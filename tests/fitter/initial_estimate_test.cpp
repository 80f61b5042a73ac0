#include "fitter/initial_estimate.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/pdm.h"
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

// A start from some of the vertices (another scheme's shared points): on exact projections of a
// posed mean shape, ten vertices give the pose all of them give.
TEST(InitialEstimate, FromASubsetOfVerticesRecoversThePose) {
  const Model& model = test::fitFixtureModel();
  RigidTransform pose = model.base_pose;
  pose.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix() * pose.R;
  pose.t += Eigen::Vector3d(15, -10, 40);
  const std::vector<Eigen::Vector2d> all =
      projectPoints(model.camera, pose, shapeInstance(model.pdm, Eigen::VectorXd()));
  std::vector<int> vertices;
  std::vector<Eigen::Vector2d> points;
  for (int k = 0; k < model.vertexCount(); k += model.vertexCount() / 10) {
    vertices.push_back(k);
    points.push_back(all[k]);
  }
  ASSERT_GE(vertices.size(), 10u);
  const InitialEstimate e = initialEstimateFromPoints(model, vertices, points);
  EXPECT_LT((e.pose.t - pose.t).norm(), 0.5);  // mm
  EXPECT_LT((e.pose.R - pose.R).norm(), 1e-3);
  EXPECT_THROW(initialEstimateFromPoints(model, {0, 1, 2}, {all[0], all[1], all[2]}), Error);
  EXPECT_THROW(initialEstimateFromPoints(model, {0, 1, 2, 9999}, {all[0], all[1], all[2], all[3]}),
               Error);
}

}  // namespace
}  // namespace aam25d
