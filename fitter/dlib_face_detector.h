#pragma once
// dlib's HOG frontal face detector (five components, roughly +-40 deg of yaw) as a
// FaceDetector: aam25d-fit --detector dlib, and the face search of DlibLandmarkSource.
#include <memory>

#include "common/face_detector.h"

namespace aam25d {

// The face is searched on the image, or on a copy scaled to at most detect_max_side pixels
// (speed on large frames), and, when none is found there, once more at twice that scale (the
// detector's smallest face is about 80 px); boxes are in full-resolution pixels.
class DlibFaceDetector : public FaceDetector {
 public:
  explicit DlibFaceDetector(int detect_max_side = 512);
  ~DlibFaceDetector() override;
  DlibFaceDetector(const DlibFaceDetector&) = delete;
  DlibFaceDetector& operator=(const DlibFaceDetector&) = delete;

  std::string name() const override { return "dlib"; }
  std::vector<cv::Rect> detect(const cv::Mat& image, int min_width = 40) const override;
  // The boxes scoring at least kCandidateThreshold, the best scored first: the detections
  // (score >= 0, dlib's decision) and the near misses. dlib's HOG filters score a face turned
  // by about 30 degrees near zero: of the 50 renders of scripts/demo.sh and the fitter tests'
  // captures (yaw up to 33 degrees over textured backgrounds) 7 scored between -0.50 and
  // -0.05, and in 2 more only a background patch scored above 0. dlib's examples lower the
  // threshold to -1 to list near misses; -0.8 keeps the margin over -0.5.
  std::vector<Candidate> candidates(const cv::Mat& image, int max_count,
                                    int min_width = 40) const override;
  static constexpr double kCandidateThreshold = -0.8;

 private:
  struct Impl;  // keeps dlib's headers out of every includer
  std::unique_ptr<Impl> impl_;
};

// `image` (8-bit grey, BGR or BGRA) as 8-bit BGR, sharing the pixels when it already is; Error
// for other types. dlib's bgr_pixel matches OpenCV's channel order.
cv::Mat dlibBgrImage(const cv::Mat& image, const std::string& caller);

}  // namespace aam25d
