#include "calib/chessboard.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "test_data.h"

namespace aam25d {
namespace {

// A synthetic board with known corner positions: squares of `side` pixels, margin `margin`.
cv::Mat renderBoard(cv::Size inner, int side, int margin) {
  const int cols = inner.width + 1, rows = inner.height + 1;
  cv::Mat img(rows * side + 2 * margin, cols * side + 2 * margin, CV_8U, cv::Scalar(255));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if ((r + c) % 2 == 0)
        cv::rectangle(img, cv::Rect(margin + c * side, margin + r * side, side, side), 0,
                      cv::FILLED);
  return img;
}

TEST(ChessboardTest, ObjectPointsAreARowMajorGrid) {
  auto pts = chessboardObjectPoints(cv::Size(9, 6), 25.0);
  ASSERT_EQ(pts.size(), 54u);
  EXPECT_FLOAT_EQ(pts[1].x, 25.0f);
  EXPECT_FLOAT_EQ(pts[1].y, 0.0f);
  EXPECT_FLOAT_EQ(pts[9].x, 0.0f);
  EXPECT_FLOAT_EQ(pts[9].y, 25.0f);
  EXPECT_FLOAT_EQ(pts[53].x, 200.0f);
  EXPECT_FLOAT_EQ(pts[53].y, 125.0f);
  for (const auto& p : pts) EXPECT_EQ(p.z, 0.0f);
}

TEST(ChessboardTest, FindsSyntheticBoardToSubPixelAccuracy) {
  const cv::Size inner(9, 6);
  const int side = 40, margin = 60;
  cv::Mat img = renderBoard(inner, side, margin);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.0);
  auto corners = detectChessboard(img, inner);
  ASSERT_TRUE(corners.has_value());
  ASSERT_EQ(corners->size(), 54u);
  // Corners lie on square boundaries (pixel edges at k - 0.5); the order may start at either end.
  double max_err = 0;
  for (const cv::Point2f& p : *corners) {
    const double gx = (p.x + 0.5 - margin) / side, gy = (p.y + 0.5 - margin) / side;
    max_err = std::max(
        {max_err, std::abs(gx - std::round(gx)) * side, std::abs(gy - std::round(gy)) * side});
  }
  EXPECT_LT(max_err, 0.2);
}

TEST(ChessboardTest, DownscaledSearchRefinesAtFullResolution) {
  const cv::Size inner(9, 6);
  cv::Mat img = renderBoard(inner, 120, 150);  // 1500 px wide: searched at reduced size
  cv::GaussianBlur(img, img, cv::Size(7, 7), 1.5);
  ChessboardDetectParams params;
  params.max_detect_side = 600;
  auto corners = detectChessboard(img, inner, params);
  ASSERT_TRUE(corners.has_value());
  for (const cv::Point2f& p : *corners) {
    const double gx = (p.x + 0.5 - 150) / 120.0;
    EXPECT_LT(std::abs(gx - std::round(gx)) * 120.0, 0.2);
  }
}

TEST(ChessboardTest, NoBoardGivesNullopt) {
  cv::Mat blank(480, 640, CV_8U, cv::Scalar(128));
  EXPECT_FALSE(detectChessboard(blank, cv::Size(9, 6)).has_value());
  EXPECT_FALSE(detectChessboard(cv::Mat(), cv::Size(9, 6)).has_value());
  // Searching for a larger grid than the board has must fail, not return a partial grid.
  cv::Mat img = renderBoard(cv::Size(9, 6), 40, 60);
  auto other = detectChessboard(img, cv::Size(10, 6));
  EXPECT_FALSE(other.has_value());
}

TEST(ChessboardTest, FindsBoardInOpenCvSample) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  cv::Mat img = cv::imread(test::sharedData("stereo-chessboard/left01.jpg"));
  ASSERT_FALSE(img.empty());
  auto corners = detectChessboard(img, cv::Size(9, 6));
  ASSERT_TRUE(corners.has_value());
  EXPECT_EQ(corners->size(), 54u);
}

}  // namespace
}  // namespace aam25d
