#pragma once
// dlib's 68-point iBUG shape predictor behind its HOG face detector: the automatic start's
// first choice (fitter/automatic_start.h) and the builder's landmark bootstrap (aam25d-landmark).
// Built only with AAM25D_WITH_DLIB.
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>

#include "common/face_detector.h"
#include "common/landmark_source.h"
#include "common/landmarks.h"

namespace aam25d {

inline constexpr char kDefaultDlibPredictorPath[] =
    "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

// dlib's HOG frontal face detector (fitter/dlib_face_detector.h, searching at most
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
