#pragma once
// Where 2D landmarks come from for images that have no landmark file: a detector that finds the
// face and places the points. dlib's 68-point predictor is one (fitter/dlib_landmark_source.h,
// the automatic start's first choice); builder/landmark_source.h adds a fitted AAM. aam25d-build
// bootstraps landmarks with them.
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>

#include "common/landmarks.h"

namespace aam25d {

class LandmarkSource {
 public:
  virtual ~LandmarkSource() = default;
  virtual std::string name() const = 0;
  // Landmarks of the face in `image` (8-bit BGR, BGRA or grey, as cv::imread gives), or nullopt
  // when no face is found. Not thread-safe: one source per thread.
  virtual std::optional<Landmarks2D> detect(const cv::Mat& image) = 0;
};

}  // namespace aam25d
