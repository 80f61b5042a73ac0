#include "fitter/haar_face_detector.h"

#include <algorithm>
#include <cstdlib>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace aam25d {

std::string defaultFaceCascadePath() {
  if (const char* env = std::getenv("AAM25D_FACE_CASCADE")) return env;
  return "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
}

HaarFaceDetector::HaarFaceDetector(const std::string& cascade_path) {
  if (!cascade_.load(cascade_path))
    throw Error(cascade_path, "cannot load the face detector cascade (Debian package opencv-data)");
}

std::vector<cv::Rect> HaarFaceDetector::detect(const cv::Mat& image, int min_width) const {
  if (image.empty()) return {};
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  else
    grey = image;
  if (grey.depth() != CV_8U) grey.convertTo(grey, CV_8U);
  // Into its own buffer: an 8-bit grey `grey` still shares the caller's pixels.
  cv::Mat equalised;
  cv::equalizeHist(grey, equalised);
  std::vector<cv::Rect> faces;
  cascade_.detectMultiScale(equalised, faces, 1.1, 4, 0, cv::Size(min_width, min_width));
  std::sort(faces.begin(), faces.end(),
            [](const cv::Rect& a, const cv::Rect& b) { return a.area() > b.area(); });
  return faces;
}

}  // namespace aam25d
