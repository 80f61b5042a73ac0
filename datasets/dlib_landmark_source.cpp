#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_processing/shape_predictor.h>
#include <dlib/image_transforms.h>
#include <dlib/opencv/cv_image.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "datasets/landmark_source.h"
#include "common/error.h"

namespace aam25d {

struct DlibLandmarkSource::Impl {
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  dlib::shape_predictor predictor;
  int detect_max_side = 512;
};

DlibLandmarkSource::DlibLandmarkSource(const std::string& predictor_path, int detect_max_side)
    : impl_(std::make_unique<Impl>()) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(predictor_path, ec)) {
    throw Error(predictor_path,
                "dlib shape predictor not found (Debian package libdlib-data "
                "installs it; or give its path)");
  }
  try {
    dlib::deserialize(predictor_path) >> impl_->predictor;
  } catch (const std::exception& e) {
    throw Error(predictor_path, std::string("cannot read the dlib shape predictor: ") + e.what());
  }
  if (impl_->predictor.num_parts() == 0) {
    throw Error(predictor_path, "the dlib shape predictor has no parts");
  }
  impl_->detect_max_side = std::max(64, detect_max_side);
}

DlibLandmarkSource::~DlibLandmarkSource() = default;

std::optional<Landmarks2D> DlibLandmarkSource::detect(const cv::Mat& image) {
  if (image.empty()) throw Error("DlibLandmarkSource::detect: empty image");
  if (image.depth() != CV_8U) {
    throw Error("DlibLandmarkSource::detect: expects an 8-bit image, got OpenCV type " +
                std::to_string(image.type()));
  }
  // dlib's bgr_pixel matches OpenCV's channel order, so cv_image wraps the Mat without a copy;
  // grey and BGRA inputs become BGR first.
  cv::Mat bgr;
  switch (image.channels()) {
    case 3:
      bgr = image;
      break;
    case 1:
      cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
      break;
    case 4:
      cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
      break;
    default:
      throw Error("DlibLandmarkSource::detect: expects 1, 3 or 4 channels, got " +
                  std::to_string(image.channels()));
  }

  // The HOG search dominates the cost and grows with the pixel count, so it runs on a copy of
  // at most detect_max_side pixels; the predictor is cheap and gets the full resolution.
  const int max_side = std::max(bgr.cols, bgr.rows);
  const bool downscaled = max_side > impl_->detect_max_side;
  const double scale = downscaled ? double(impl_->detect_max_side) / max_side : 1.0;
  cv::Mat small = bgr;
  if (downscaled) cv::resize(bgr, small, cv::Size(), scale, scale, cv::INTER_AREA);
  dlib::cv_image<dlib::bgr_pixel> small_view(small);

  std::vector<dlib::rectangle> faces;
  if (downscaled) faces = impl_->detector(small_view);
  if (faces.empty()) {
    // Small images, or a face too small at the reduced scale: one pyramid level up (the
    // detector's smallest face is about 80 px).
    dlib::pyramid_down<2> pyramid;
    dlib::array2d<dlib::bgr_pixel> up;
    dlib::pyramid_up(small_view, up, pyramid);
    for (const dlib::rectangle& r : impl_->detector(up)) {
      faces.push_back(pyramid.rect_down(r));
    }
  }
  if (faces.empty()) return std::nullopt;

  const dlib::rectangle& best = *std::max_element(
      faces.begin(), faces.end(),
      [](const dlib::rectangle& a, const dlib::rectangle& b) { return a.area() < b.area(); });
  // Back to full-resolution pixel centres (cv::resize maps x_small = (x + 0.5) * s - 0.5).
  auto up_x = [&](double v) { return (v + 0.5) / scale - 0.5; };
  const dlib::rectangle box(std::lround(up_x(best.left())), std::lround(up_x(best.top())),
                            std::lround(up_x(best.right())), std::lround(up_x(best.bottom())));

  dlib::cv_image<dlib::bgr_pixel> full_view(bgr);
  const dlib::full_object_detection shape = impl_->predictor(full_view, box);
  Landmarks2D landmarks;
  landmarks.points.reserve(shape.num_parts());
  for (unsigned long i = 0; i < shape.num_parts(); ++i) {
    landmarks.points.emplace_back(shape.part(i).x(), shape.part(i).y());
  }
  landmarks.scheme = schemeForCount(landmarks.points.size());
  landmarks.source = name();
  return landmarks;
}

}  // namespace aam25d
