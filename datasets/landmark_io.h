#pragma once
// Readers and writers for the 2D landmark files we meet: iBUG .pts, IMM/AAM-API .asf, the
// `index x y` .dat of the IMM redistribution, and our own JSON form.
//
// Coordinates in memory are always Landmarks2D's convention: pixels, (0,0) = centre of the
// top-left pixel. Per format:
//   .pts  iBUG 300-W files are 1-based (Matlab): the reader subtracts 1, writePts adds it back.
//   .asf  x, y are relative to the image size in [0,1]: pixel = x * width, y * height.
//   .dat  integer pixels taken as they are (the files give no convention; at most 1 px apart).
//   .json {"scheme": "ibug68", "points": [[x, y], ...]} in the in-memory convention.
// Every problem (missing or unreadable file, garbage token, NaN/Inf, wrong count, bad index)
// throws aam25d::Error naming the file, and the line where there is one.
#include <optional>
#include <string>

#include <opencv2/core/types.hpp>

#include "common/landmarks.h"

namespace aam25d {

// Reads any supported file, chosen by extension (case-insensitive). With expected_count >= 0 a
// file holding a different number of points is an error.
Landmarks2D readLandmarks(const std::string& path, int expected_count = -1);

Landmarks2D readPts(const std::string& path);
Landmarks2D readDat(const std::string& path);
Landmarks2D readLandmarksJson(const std::string& path);
// image_size converts the relative coordinates to pixels. When it is empty the size is taken from
// the image: the host image named in the file, else an image with the same stem beside it.
Landmarks2D readAsf(const std::string& path, cv::Size image_size = cv::Size());

// Writers go through a temporary file renamed into place; non-finite points are refused.
void writePts(const std::string& path, const Landmarks2D& landmarks);
void writeLandmarksJson(const std::string& path, const Landmarks2D& landmarks);

// The landmark file of an image: same stem with .pts, .json, .dat or .asf (tried in this order,
// lower then upper case), beside the image or in landmark_dir.
std::optional<std::string> findLandmarkFile(const std::string& image_path);
std::optional<std::string> findLandmarkFile(const std::string& image_path,
                                            const std::string& landmark_dir);

}  // namespace aam25d
