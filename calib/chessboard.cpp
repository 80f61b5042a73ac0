#include "calib/chessboard.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace aam25d {

namespace {

cv::Mat toGrey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

// Shortest distance between grid neighbours: bounds the sub-pixel search window so that it never
// reaches the next corner on small or oblique boards.
double minNeighbourDistance(const std::vector<cv::Point2f>& corners, cv::Size size) {
  double best = 1e9;
  for (int r = 0; r < size.height; ++r) {
    for (int c = 0; c < size.width; ++c) {
      const cv::Point2f& p = corners[r * size.width + c];
      if (c + 1 < size.width) best = std::min(best, cv::norm(p - corners[r * size.width + c + 1]));
      if (r + 1 < size.height)
        best = std::min(best, cv::norm(p - corners[(r + 1) * size.width + c]));
    }
  }
  return best;
}

}  // namespace

std::optional<std::vector<cv::Point2f>> detectChessboard(const cv::Mat& image,
                                                         cv::Size inner_corners,
                                                         const ChessboardDetectParams& params) {
  if (image.empty() || inner_corners.width < 2 || inner_corners.height < 2) return std::nullopt;
  cv::Mat grey = toGrey(image);
  if (grey.depth() != CV_8U) grey.convertTo(grey, CV_8U);

  const int longer = std::max(grey.cols, grey.rows);
  double scale = 1.0;
  cv::Mat search = grey;
  if (params.max_detect_side > 0 && longer > params.max_detect_side) {
    scale = static_cast<double>(params.max_detect_side) / longer;
    cv::resize(grey, search, cv::Size(), scale, scale, cv::INTER_AREA);
  }

  std::vector<cv::Point2f> corners;
  bool found = cv::findChessboardCorners(
      search, inner_corners, corners,
      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
  if (!found && params.try_sector_based) {
    corners.clear();
    found = cv::findChessboardCornersSB(search, inner_corners, corners,
                                        cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE);
  }
  const size_t expected = static_cast<size_t>(inner_corners.area());
  if (!found || corners.size() != expected) return std::nullopt;

  if (scale != 1.0) {
    // Pixel centres: p_full = (p_small + 0.5) / scale - 0.5.
    for (cv::Point2f& p : corners) {
      p.x = static_cast<float>((p.x + 0.5) / scale - 0.5);
      p.y = static_cast<float>((p.y + 0.5) / scale - 0.5);
    }
  }
  const double spacing = minNeighbourDistance(corners, inner_corners);
  const int half = std::clamp(static_cast<int>(std::floor(0.4 * spacing)), 2, 11);
  cv::cornerSubPix(grey, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.01));
  for (const cv::Point2f& p : corners) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return std::nullopt;
  }
  return corners;
}

std::vector<cv::Point3f> chessboardObjectPoints(cv::Size inner_corners, double square_mm) {
  std::vector<cv::Point3f> points;
  points.reserve(static_cast<size_t>(std::max(0, inner_corners.area())));
  for (int r = 0; r < inner_corners.height; ++r) {
    for (int c = 0; c < inner_corners.width; ++c) {
      points.emplace_back(static_cast<float>(c * square_mm), static_cast<float>(r * square_mm),
                          0.0f);
    }
  }
  return points;
}

}  // namespace aam25d
