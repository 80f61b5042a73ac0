#pragma once
// What a fit's initial estimate needs from a face detector: boxes, largest first. The fitting
// library ships OpenCV's Viola-Jones cascade (fitter/haar_face_detector.h) and
// dlib's HOG detector (fitter/dlib_face_detector.h). Each detector's boxes sit differently
// on a face, so a model stores one box relation per detector name (Model::box_relations).
#include <algorithm>
#include <iterator>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

namespace aam25d {

// The face detectors a model may store box relations for, and aam25d-fit --detector takes:
// OpenCV's Viola-Jones cascade (the paper's) and dlib's HOG detector. The one list.
inline constexpr const char* kFaceDetectorNames[] = {"haar", "dlib"};

inline bool isFaceDetectorName(const std::string& name) {
  return std::any_of(std::begin(kFaceDetectorNames), std::end(kFaceDetectorNames),
                     [&](const char* known) { return name == known; });
}

class FaceDetector {
 public:
  virtual ~FaceDetector() = default;
  // One of kFaceDetectorNames: the key of the model's box relation for this detector.
  virtual std::string name() const = 0;
  // Faces in `image` (8-bit BGR, BGRA or grey), largest first; faces narrower than min_width
  // pixels are ignored. Not thread-safe: one detector per thread.
  virtual std::vector<cv::Rect> detect(const cv::Mat& image, int min_width = 40) const = 0;

  // A place that may hold the face, for a caller that checks each one (aam25d-fit fits them all
  // and keeps the fit the model explains best). `detected`: the detector's own decision says
  // face; the others are the boxes a detector with scores rated just below its threshold.
  struct Candidate {
    cv::Rect box;
    bool detected = true;
  };
  // At most `max_count` candidates, the likeliest first. By default the detections, largest
  // first; a detector with scores overrides it.
  virtual std::vector<Candidate> candidates(const cv::Mat& image, int max_count,
                                            int min_width = 40) const {
    std::vector<Candidate> out;
    for (const cv::Rect& box : detect(image, min_width)) out.push_back({box, true});
    out.resize(std::min<size_t>(out.size(), static_cast<size_t>(std::max(0, max_count))));
    return out;
  }
};

}  // namespace aam25d
