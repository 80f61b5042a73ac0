#pragma once
// OpenCV's frontal Viola-Jones cascade, the paper's detector (section 5).
#include <opencv2/objdetect.hpp>
#include <string>

#include "common/face_detector.h"

namespace aam25d {

// The cascade shipped by Debian's opencv-data ($AAM25D_FACE_CASCADE overrides).
std::string defaultFaceCascadePath();

class HaarFaceDetector : public FaceDetector {
 public:
  // Throws Error naming the file if the cascade cannot be loaded.
  explicit HaarFaceDetector(const std::string& cascade_path = defaultFaceCascadePath());
  std::string name() const override { return "haar"; }
  // On the histogram-equalised grey image.
  std::vector<cv::Rect> detect(const cv::Mat& image, int min_width = 40) const override;

 private:
  mutable cv::CascadeClassifier cascade_;  // detectMultiScale is not const
};

}  // namespace aam25d
