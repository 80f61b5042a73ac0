#include "fitter/dlib_face_detector.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "datasets/landmark_io.h"
#include "fitter/initial_estimate.h"
#include "test_data.h"

namespace aam25d {
namespace {

#if AAM25D_WITH_DLIB

// A face of IMM: one box, around the annotated landmarks, whose relation to them is near the
// default aam25d-fit uses for dlib (dlib's boxes are squares from the brows to the chin).
TEST(DlibFaceDetector, FindsTheImmFaceAroundItsLandmarks) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  const std::string path = test::sharedData("imm/05-1m.jpg");
  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << path;
  const Landmarks2D truth = readLandmarks(test::sharedData("imm/05-1m.dat"), 58);
  const DlibFaceDetector detector;
  EXPECT_EQ(detector.name(), "dlib");
  const std::vector<cv::Rect> faces = detector.detect(image);
  ASSERT_EQ(faces.size(), 1u);
  EXPECT_NEAR(faces[0].width, faces[0].height, 2);
  const std::optional<BoxRelation> r = boxRelationInImage(detector, image, truth.points);
  ASSERT_TRUE(r.has_value());
  const BoxRelation d = defaultBoxRelation("dlib");
  EXPECT_NEAR(r->dx, d.dx, 0.08);
  EXPECT_NEAR(r->dy, d.dy, 0.15);
  EXPECT_NEAR(r->width, d.width, 0.15);
  // Faces narrower than min_width are not reported.
  EXPECT_TRUE(detector.detect(image, faces[0].width + 1).empty());
}

// The candidates: the detection first and flagged, then near misses (none flagged, none
// repeating a likelier box), at most max_count; on a chessboard nothing detected.
TEST(DlibFaceDetector, CandidatesAreTheDetectionsThenTheNearMisses) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  const cv::Mat image = cv::imread(test::sharedData("imm/05-1m.jpg"), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  const DlibFaceDetector detector;
  const std::vector<cv::Rect> faces = detector.detect(image);
  ASSERT_EQ(faces.size(), 1u);
  const std::vector<FaceDetector::Candidate> all = detector.candidates(image, 3);
  ASSERT_GE(all.size(), 1u);
  ASSERT_LE(all.size(), 3u);
  EXPECT_EQ(all[0].box, faces[0]);
  EXPECT_TRUE(all[0].detected);
  for (size_t i = 1; i < all.size(); ++i) {
    EXPECT_FALSE(all[i].detected);
    for (size_t j = 0; j < i; ++j) {
      const double both = (all[i].box & all[j].box).area();
      EXPECT_LE(both / (all[i].box.area() + all[j].box.area() - both), 0.5);
    }
  }
  const std::vector<FaceDetector::Candidate> one = detector.candidates(image, 1);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].box, faces[0]);
  EXPECT_TRUE(detector.candidates(image, 0).empty());
  EXPECT_TRUE(detector.candidates(cv::Mat(), 3).empty());

  const cv::Mat board = cv::imread(test::sharedData("stereo-chessboard/left01.jpg"));
  ASSERT_FALSE(board.empty());
  for (const FaceDetector::Candidate& c : detector.candidates(board, 3)) EXPECT_FALSE(c.detected);
}

TEST(DlibFaceDetector, NoFaceOnAChessboardAndEmptyImages) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  const cv::Mat board = cv::imread(test::sharedData("stereo-chessboard/left01.jpg"));
  ASSERT_FALSE(board.empty());
  const DlibFaceDetector detector;
  EXPECT_TRUE(detector.detect(board).empty());
  EXPECT_TRUE(detector.detect(cv::Mat()).empty());
  EXPECT_THROW(detector.detect(cv::Mat(50, 50, CV_32FC1, cv::Scalar(0))), Error);
}

#else

TEST(DlibFaceDetector, NotBuilt) { GTEST_SKIP() << "built without AAM25D_WITH_DLIB"; }

#endif

}  // namespace
}  // namespace aam25d
