#include "fitter/initial_estimate.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/pdm.h"
#include "fit_fixture.h"
#include "fitter/haar_face_detector.h"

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
  const HaarFaceDetector detector;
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
  EXPECT_TRUE(HaarFaceDetector().detect(image).empty());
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

// A stand-in detector that reports fixed boxes, for the relation's arithmetic.
class FixedBoxes : public FaceDetector {
 public:
  explicit FixedBoxes(std::vector<cv::Rect> boxes) : boxes_(std::move(boxes)) {}
  std::string name() const override { return "dlib"; }
  std::vector<cv::Rect> detect(const cv::Mat&, int) const override { return boxes_; }

 private:
  std::vector<cv::Rect> boxes_;
};

// Landmarks spanning x 40..80, y 50..90 (centre 60, 70): in a 50-pixel box at (30, 40), the
// centre is 5 px right of and 5 px below the box centre (0.1 widths), 0.8 box widths wide. A
// box that does not contain the centre is passed over; none: no relation.
TEST(BoxRelation, MeasuredFromTheDetectionAroundTheLandmarks) {
  const std::vector<Eigen::Vector2d> landmarks = {{40, 50}, {80, 90}, {60, 60}};
  const cv::Mat image(120, 120, CV_8UC1, cv::Scalar(0));
  const FixedBoxes boxes({cv::Rect(0, 0, 20, 20), cv::Rect(30, 40, 50, 50)});
  const std::optional<BoxRelation> r = boxRelationInImage(boxes, image, landmarks);
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->dx, 0.1, 1e-12);
  EXPECT_NEAR(r->dy, 0.1, 1e-12);
  EXPECT_NEAR(r->width, 0.8, 1e-12);
  EXPECT_FALSE(boxRelationInImage(FixedBoxes({cv::Rect(0, 0, 20, 20)}), image, landmarks));
  EXPECT_FALSE(boxRelationInImage(boxes, image, {}));
}

TEST(BoxRelation, MedianOfThreeOrMoreElseNone) {
  EXPECT_FALSE(medianBoxRelation({{0, 0, 1}, {0, 0, 1}}).has_value());
  const std::optional<BoxRelation> m =
      medianBoxRelation({{0.1, 0.3, 0.9}, {-0.2, 0.1, 0.7}, {0.0, 0.2, 5.0}});
  ASSERT_TRUE(m.has_value());
  EXPECT_DOUBLE_EQ(m->dx, 0.0);
  EXPECT_DOUBLE_EQ(m->dy, 0.2);
  EXPECT_DOUBLE_EQ(m->width, 0.9);
}

// The model's own relation for the detector that ran, else that detector's default; the start
// then places the mean shape's bounding box where the relation says.
TEST(BoxRelation, EachDetectorUsesItsOwnRelation) {
  Model model = test::fitFixtureModel();
  model.box_relations.clear();
  model.box_relations["dlib"] = Eigen::Vector3d(0.05, 0.1, 0.9);
  const BoxRelation dlib = boxRelationOf(model, "dlib");
  EXPECT_EQ(dlib.dx, 0.05);
  EXPECT_EQ(dlib.width, 0.9);
  const BoxRelation haar = boxRelationOf(model, "haar");
  EXPECT_EQ(haar.dy, defaultBoxRelation("haar").dy);
  EXPECT_NE(defaultBoxRelation("haar").width, defaultBoxRelation("dlib").width);
  EXPECT_THROW(defaultBoxRelation("mtcnn"), Error);

  const cv::Rect box(200, 150, 200, 200);
  const FixedBoxes boxes({box});
  const std::optional<InitialEstimate> start =
      detectInitialEstimate(model, boxes, cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)));
  ASSERT_TRUE(start.has_value());
  const std::vector<Eigen::Vector2d> placed =
      projectPoints(model.camera, start->pose, shapeInstance(model.pdm, Eigen::VectorXd()));
  Eigen::Vector2d lo = placed[0], hi = placed[0];
  for (const auto& p : placed) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // PnP fits a rigid pose to the scaled s0p (perspective, so not exactly the scaled picture):
  // the centre within a few pixels, the width within 5 %.
  EXPECT_NEAR(0.5 * (lo.x() + hi.x()), 300 + 0.05 * 200, 3.0);
  EXPECT_NEAR(0.5 * (lo.y() + hi.y()), 250 + 0.1 * 200, 3.0);
  EXPECT_NEAR(hi.x() - lo.x(), 0.9 * 200, 9.0);
}

}  // namespace
}  // namespace aam25d
