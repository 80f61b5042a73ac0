#pragma once
// Chessboard detection for calibration: inner-corner grids found with OpenCV's detectors and
// refined to sub-pixel accuracy at the image's full resolution.
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace aam25d {

struct ChessboardDetectParams {
  // Images whose longer side exceeds this are searched at reduced size (the search is the slow
  // part on large frames); corners are then refined on the full-resolution image.
  int max_detect_side = 1000;
  bool try_sector_based = true;  // fall back to cv::findChessboardCornersSB
};

// Inner corners (row by row, `inner_corners.width` per row) of a chessboard in `image` (grey or
// colour), refined to sub-pixel accuracy; std::nullopt when no complete board is found.
std::optional<std::vector<cv::Point2f>> detectChessboard(
    const cv::Mat& image, cv::Size inner_corners,
    const ChessboardDetectParams& params = ChessboardDetectParams());

// The board's corners in its own frame (z = 0), in the same order as detectChessboard returns
// them, `square_mm` apart.
std::vector<cv::Point3f> chessboardObjectPoints(cv::Size inner_corners, double square_mm);

}  // namespace aam25d
