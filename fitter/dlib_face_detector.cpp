#include "fitter/dlib_face_detector.h"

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

namespace {

struct ScoredBox {
  cv::Rect box;
  double confidence = 0;
};

double overlap(const cv::Rect& a, const cv::Rect& b) {
  const double both = (a & b).area();
  return both / (a.area() + b.area() - both);
}

// The HOG search for boxes scoring at least `threshold` (dlib's own decision: 0), in
// full-resolution pixels: on the image (a reduced copy of a large one), and one pyramid level up
// only when that finds no face scoring 0 (a face too small for the detector's 80-pixel window at
// that scale). The search up costs four times the pixels: searching there first spent 50 ms of
// a 90 ms photograph fit on faces the image's own scale finds.
std::vector<ScoredBox> searchFaces(dlib::frontal_face_detector& detector, int detect_max_side,
                                   const cv::Mat& bgr, double threshold, int min_width) {
  // The HOG search dominates the cost and grows with the pixel count: a reduced copy.
  const int max_side = std::max(bgr.cols, bgr.rows);
  const bool downscaled = max_side > detect_max_side;
  const double scale = downscaled ? double(detect_max_side) / max_side : 1.0;
  cv::Mat small = bgr;
  if (downscaled) cv::resize(bgr, small, cv::Size(), scale, scale, cv::INTER_AREA);
  dlib::cv_image<dlib::bgr_pixel> small_view(small);

  std::vector<dlib::rect_detection> found;
  detector(small_view, found, threshold);
  const auto detected = [](const dlib::rect_detection& d) { return d.detection_confidence >= 0; };
  if (std::none_of(found.begin(), found.end(), detected)) {
    dlib::pyramid_down<2> pyramid;
    dlib::array2d<dlib::bgr_pixel> up;
    dlib::pyramid_up(small_view, up, pyramid);
    std::vector<dlib::rect_detection> up_found;
    detector(up, up_found, threshold);
    for (dlib::rect_detection& d : up_found) {
      d.rect = pyramid.rect_down(d.rect);
      found.push_back(d);
    }
  }
  // Back to full-resolution pixel centres (cv::resize maps x_small = (x + 0.5) * s - 0.5).
  auto full = [&](double v) { return static_cast<int>(std::lround((v + 0.5) / scale - 0.5)); };
  std::vector<ScoredBox> faces;
  for (const dlib::rect_detection& d : found) {
    const cv::Rect box(cv::Point(full(d.rect.left()), full(d.rect.top())),
                       cv::Point(full(d.rect.right()) + 1, full(d.rect.bottom()) + 1));
    if (box.width >= min_width) faces.push_back({box, d.detection_confidence});
  }
  return faces;
}

}  // namespace

std::vector<cv::Rect> DlibFaceDetector::detect(const cv::Mat& image, int min_width) const {
  if (image.empty()) return {};
  const cv::Mat bgr = dlibBgrImage(image, "DlibFaceDetector::detect");
  std::vector<cv::Rect> faces;
  for (const ScoredBox& f : searchFaces(impl_->detector, impl_->detect_max_side, bgr, 0, min_width))
    faces.push_back(f.box);
  std::stable_sort(faces.begin(), faces.end(),
                   [](const cv::Rect& a, const cv::Rect& b) { return a.area() > b.area(); });
  return faces;
}

std::vector<FaceDetector::Candidate> DlibFaceDetector::candidates(const cv::Mat& image,
                                                                  int max_count,
                                                                  int min_width) const {
  if (image.empty() || max_count < 1) return {};
  const cv::Mat bgr = dlibBgrImage(image, "DlibFaceDetector::candidates");
  std::vector<ScoredBox> found =
      searchFaces(impl_->detector, impl_->detect_max_side, bgr, kCandidateThreshold, min_width);
  std::stable_sort(found.begin(), found.end(), [](const ScoredBox& a, const ScoredBox& b) {
    return a.confidence > b.confidence;
  });
  // The two scales' searches may find one face twice: a box mostly inside a likelier one is
  // that one.
  std::vector<Candidate> out;
  for (const ScoredBox& f : found) {
    const bool repeated = std::any_of(
        out.begin(), out.end(), [&](const Candidate& c) { return overlap(c.box, f.box) > 0.5; });
    if (!repeated) out.push_back({f.box, f.confidence >= 0});
    if (static_cast<int>(out.size()) == max_count) break;
  }
  return out;
}

}  // namespace aam25d
