#pragma once
// What a fit's initial estimate needs from a face detector: boxes, largest first. The fitting
// library ships OpenCV's Viola-Jones cascade (fitter/haar_face_detector.h); datasets/ adds
// dlib's HOG detector (datasets/dlib_face_detector.h). Each detector's boxes sit differently
// on a face, so a model stores one box relation per detector name (Model::box_relations).
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

namespace aam25d {

class FaceDetector {
 public:
  virtual ~FaceDetector() = default;
  // "haar" or "dlib": the key of the model's box relation for this detector.
  virtual std::string name() const = 0;
  // Faces in `image` (8-bit BGR, BGRA or grey), largest first; faces narrower than min_width
  // pixels are ignored. Not thread-safe: one detector per thread.
  virtual std::vector<cv::Rect> detect(const cv::Mat& image, int min_width = 40) const = 0;
};

}  // namespace aam25d
