#include "fitter/dlib_landmark_source.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "builder/landmark_source.h"
#include "common/error.h"
#include "datasets/landmark_io.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

#if AAM25D_WITH_DLIB

// Loading the 95 MB predictor takes a second or two: once for the whole suite.
class DlibLandmarkSourceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (fs::exists(kDefaultDlibPredictorPath)) source_ = new DlibLandmarkSource();
  }
  static void TearDownTestSuite() {
    delete source_;
    source_ = nullptr;
  }
  void SetUp() override {
    if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
    if (!source_) GTEST_SKIP() << "no dlib predictor at " << kDefaultDlibPredictorPath;
  }
  static DlibLandmarkSource* source_;
};
DlibLandmarkSource* DlibLandmarkSourceTest::source_ = nullptr;

void expectFaceInside(const std::optional<Landmarks2D>& lm, const cv::Mat& image) {
  ASSERT_TRUE(lm.has_value());
  ASSERT_EQ(lm->size(), 68u);
  EXPECT_EQ(lm->scheme, "ibug68");
  for (const Eigen::Vector2d& p : lm->points) {
    EXPECT_GE(p.x(), 0);
    EXPECT_LT(p.x(), image.cols);
    EXPECT_GE(p.y(), 0);
    EXPECT_LT(p.y(), image.rows);
  }
  // A face, not a speck: the jaw line (points 0 and 16) spans a fair part of the image.
  EXPECT_GT((lm->points[16] - lm->points[0]).norm(), image.cols / 10.0);
}

TEST_F(DlibLandmarkSourceTest, FindsFaceInSideCamera) {
  const std::string path = test::sharedData("utwente-3cam/subject2/left/subject2_Left_1.jpg");
  cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << path;
  std::optional<Landmarks2D> lm = source_->detect(image);
  expectFaceInside(lm, image);
  // Eyes above the mouth: the points are in iBUG order, not scrambled.
  EXPECT_LT(lm->points[36].y(), lm->points[57].y());
}

TEST_F(DlibLandmarkSourceTest, GreyImageWorksToo) {
  const std::string path = test::sharedData("utwente-3cam/subject2/middle/subject2_Middle_1.jpg");
  cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty()) << path;
  expectFaceInside(source_->detect(image), image);
}

TEST_F(DlibLandmarkSourceTest, NoFaceOnChessboard) {
  const std::string path = test::sharedData("stereo-chessboard/left01.jpg");
  cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << path;
  EXPECT_FALSE(source_->detect(image).has_value());
}

TEST(DlibLandmarkSource, MissingPredictorIsNamed) {
  try {
    DlibLandmarkSource source("/nonexistent/predictor.dat");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/predictor.dat"), std::string::npos);
  }
}

// The command-line tool, when it has been built.
class LandmarkToolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(test::toolPath("aam25d-landmark"))) GTEST_SKIP() << "tool not built";
  }
  std::string tool() const { return "'" + test::toolPath("aam25d-landmark") + "'"; }
};

TEST_F(LandmarkToolTest, UsageAndBadInput) {
  std::string out;
  EXPECT_EQ(test::runCommand(tool(), &out), 2) << out;
  EXPECT_EQ(test::runCommand(tool() + " --bogus x", &out), 2) << out;
  EXPECT_EQ(test::runCommand(tool() + " /nonexistent/folder_x", &out), 1) << out;
  EXPECT_NE(out.find("/nonexistent/folder_x"), std::string::npos) << out;
}

TEST_F(LandmarkToolTest, WritesPtsAndKeepsExisting) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  if (!fs::exists(kDefaultDlibPredictorPath)) GTEST_SKIP() << "no dlib predictor";
  const std::string scratch = test::makeScratchDir("lmtool");
  const std::string in = scratch + "/cam one";
  fs::create_directories(in);
  fs::copy_file(test::sharedData("utwente-3cam/subject2/left/subject2_Left_1.jpg"),
                in + "/subject2_Left_1.jpg");
  fs::copy_file(test::sharedData("stereo-chessboard/left01.jpg"), in + "/left01.jpg");
  const std::string out_dir = scratch + "/out";
  std::string out;
  ASSERT_EQ(test::runCommand(tool() + " '" + in + "' -o '" + out_dir + "'", &out), 0) << out;
  const std::string pts = out_dir + "/cam one/subject2_Left_1.pts";
  EXPECT_EQ(readLandmarks(pts, 68).scheme, "ibug68");
  EXPECT_FALSE(fs::exists(out_dir + "/cam one/left01.pts"));
  EXPECT_NE(out.find("no face: left01.jpg"), std::string::npos) << out;
  // Second run keeps the existing file.
  ASSERT_EQ(test::runCommand(tool() + " '" + in + "' -o '" + out_dir + "'", &out), 0) << out;
  EXPECT_NE(out.find("1 kept"), std::string::npos) << out;
}

#else

TEST(DlibLandmarkSource, NotBuilt) { GTEST_SKIP() << "built without AAM25D_WITH_DLIB"; }

#endif

}  // namespace
}  // namespace aam25d
