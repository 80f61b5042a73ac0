#include "datasets/dlib_face_detector.h"

#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_transforms.h>
#include <dlib/opencv/cv_image.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace aam25d {

struct DlibFaceDetector::Impl {
  // The scanner keeps scratch buffers, so a search is not const.
  mutable dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  int detect_max_side = 512;
};

DlibFaceDetector::DlibFaceDetector(int detect_max_side) : impl_(std::make_unique<Impl>()) {
  impl_->detect_max_side = std::max(64, detect_max_side);
}

DlibFaceDetector::~DlibFaceDetector() = default;

cv::Mat dlibBgrImage(const cv::Mat& image, const std::string& caller) {
  if (image.empty()) throw Error(caller + ": empty image");
  if (image.depth() != CV_8U)
    throw Error(caller + ": expects an 8-bit image, got OpenCV type " +
                std::to_string(image.type()));
  cv::Mat bgr;
  switch (image.channels()) {
    case 3:
      return image;
    case 1:
      cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
      return bgr;
    case 4:
      cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
      return bgr;
    default:
      throw Error(caller + ": expects 1, 3 or 4 channels, got " + std::to_string(image.channels()));
  }
}

std::vector<cv::Rect> DlibFaceDetector::detect(const cv::Mat& image, int min_width) const {
  if (image.empty()) return {};
  const cv::Mat bgr = dlibBgrImage(image, "DlibFaceDetector::detect");
  // The HOG search dominates the cost and grows with the pixel count: a reduced copy.
  const int max_side = std::max(bgr.cols, bgr.rows);
  const bool downscaled = max_side > impl_->detect_max_side;
  const double scale = downscaled ? double(impl_->detect_max_side) / max_side : 1.0;
  cv::Mat small = bgr;
  if (downscaled) cv::resize(bgr, small, cv::Size(), scale, scale, cv::INTER_AREA);
  dlib::cv_image<dlib::bgr_pixel> small_view(small);

  std::vector<dlib::rectangle> found;
  if (downscaled) found = impl_->detector(small_view);
  if (found.empty()) {
    // Small images, or a face too small at the reduced scale: one pyramid level up.
    dlib::pyramid_down<2> pyramid;
    dlib::array2d<dlib::bgr_pixel> up;
    dlib::pyramid_up(small_view, up, pyramid);
    for (const dlib::rectangle& r : impl_->detector(up)) found.push_back(pyramid.rect_down(r));
  }
  // Back to full-resolution pixel centres (cv::resize maps x_small = (x + 0.5) * s - 0.5).
  auto full = [&](double v) { return static_cast<int>(std::lround((v + 0.5) / scale - 0.5)); };
  std::vector<cv::Rect> faces;
  for (const dlib::rectangle& r : found) {
    const cv::Rect box(cv::Point(full(r.left()), full(r.top())),
                       cv::Point(full(r.right()) + 1, full(r.bottom()) + 1));
    if (box.width >= min_width) faces.push_back(box);
  }
  std::stable_sort(faces.begin(), faces.end(),
                   [](const cv::Rect& a, const cv::Rect& b) { return a.area() > b.area(); });
  return faces;
}

}  // namespace aam25d
