#pragma once
// Where 2D landmarks come from for images that have no landmark file: a detector that finds the
// face and places the points. dlib's 68-point predictor is here; builder/landmark_source.h adds
// a fitted AAM. aam25d-build bootstraps landmarks with them, aam25d-fit starts fits from them.
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>

#include "common/face_detector.h"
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

inline constexpr char kDefaultDlibPredictorPath[] =
    "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

// dlib's HOG frontal face detector (datasets/dlib_face_detector.h, searching at most
// detect_max_side pixels) and the 68-point iBUG shape predictor. The largest face wins; the
// points are placed on the full-resolution image. Scheme "ibug68".
class DlibLandmarkSource : public LandmarkSource {
 public:
  // Loads the predictor; a missing or unreadable file is an Error naming it.
  explicit DlibLandmarkSource(const std::string& predictor_path = kDefaultDlibPredictorPath,
                              int detect_max_side = 512);
  ~DlibLandmarkSource() override;
  DlibLandmarkSource(const DlibLandmarkSource&) = delete;
  DlibLandmarkSource& operator=(const DlibLandmarkSource&) = delete;

  std::string name() const override { return "dlib"; }
  std::optional<Landmarks2D> detect(const cv::Mat& image) override;
  // The 68 points the predictor places in `box` (full-resolution pixels) of `image`.
  Landmarks2D landmarksIn(const cv::Mat& image, const cv::Rect& box);
  // Its HOG detector (the boxes detect() and landmarksIn() work from).
  const FaceDetector& detector() const;

 private:
  struct Impl;  // keeps dlib's headers out of every includer
  std::unique_ptr<Impl> impl_;
};

}  // namespace aam25d
