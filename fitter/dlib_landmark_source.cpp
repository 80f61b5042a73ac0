#include "fitter/dlib_landmark_source.h"

#include <dlib/image_processing/shape_predictor.h>
#include <dlib/opencv/cv_image.h>

#include <exception>
#include <filesystem>
#include <vector>

#include "common/error.h"
#include "fitter/dlib_face_detector.h"

namespace aam25d {

struct DlibLandmarkSource::Impl {
  explicit Impl(int detect_max_side) : detector(detect_max_side) {}
  DlibFaceDetector detector;
  dlib::shape_predictor predictor;
};

DlibLandmarkSource::DlibLandmarkSource(const std::string& predictor_path, int detect_max_side)
    : impl_(std::make_unique<Impl>(detect_max_side)) {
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
}

DlibLandmarkSource::~DlibLandmarkSource() = default;

std::optional<Landmarks2D> DlibLandmarkSource::detect(const cv::Mat& image) {
  const cv::Mat bgr = dlibBgrImage(image, "DlibLandmarkSource::detect");
  // The HOG search on a reduced copy, the predictor (cheap) on the full resolution.
  const std::vector<cv::Rect> faces = impl_->detector.detect(bgr, 0);
  if (faces.empty()) return std::nullopt;
  return landmarksIn(bgr, faces[0]);
}

Landmarks2D DlibLandmarkSource::landmarksIn(const cv::Mat& image, const cv::Rect& box) {
  const cv::Mat bgr = dlibBgrImage(image, "DlibLandmarkSource::landmarksIn");
  const dlib::rectangle rect(box.x, box.y, box.x + box.width - 1, box.y + box.height - 1);
  dlib::cv_image<dlib::bgr_pixel> full_view(bgr);
  const dlib::full_object_detection shape = impl_->predictor(full_view, rect);
  Landmarks2D landmarks;
  landmarks.points.reserve(shape.num_parts());
  for (unsigned long i = 0; i < shape.num_parts(); ++i) {
    landmarks.points.emplace_back(shape.part(i).x(), shape.part(i).y());
  }
  landmarks.scheme = schemeForCount(landmarks.points.size());
  landmarks.source = name();
  return landmarks;
}

const FaceDetector& DlibLandmarkSource::detector() const { return impl_->detector; }

}  // namespace aam25d
