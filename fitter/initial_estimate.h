#pragma once
// The initial estimate of section 5: Viola-Jones face detection, the projected mean shape s0p
// placed in the detection box, and a PnP pose of the base mesh s0 against it (the paper uses
// POSIT), giving T_AAM = T0^-1 T_PnP (eq. 47). Also from given 2D landmarks or a given box.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/model.h"
#include "fitter/fitter.h"

namespace aam25d {

// Where the landmarks lie relative to a detection box, in box widths: the landmarks' bounding
// box centre is box centre + (dx, dy) * box width, its width is width * box width.
struct BoxRelation {
  double dx = 0.0, dy = 0.12, width = 0.92;  // OpenCV's frontal Haar cascade, iBUG 68 points
};

// The relation a model stores (Model::detector_box_relation, measured by aam25d-build on its
// training images), else the default above.
BoxRelation boxRelationOf(const Model& model);

// The OpenCV Haar cascade shipped by Debian's opencv-data ($AAM25D_FACE_CASCADE overrides).
std::string defaultFaceCascadePath();

class FaceDetector {
 public:
  // Throws Error naming the file if the cascade cannot be loaded.
  explicit FaceDetector(const std::string& cascade_path = defaultFaceCascadePath());
  // Detections, largest first; faces narrower than min_width pixels are ignored.
  std::vector<cv::Rect> detect(const cv::Mat& image, int min_width = 40) const;

 private:
  mutable cv::CascadeClassifier cascade_;  // detectMultiScale is not const
};

// Pose of the mean shape whose projection best matches `landmarks` (one per model vertex):
// EPnP, then Levenberg-Marquardt on the reprojection error, distortion included. For a 2D model:
// the least-squares similarity of the mean shape onto the landmarks (p = 0).
InitialEstimate initialEstimateFromLandmarks(const Model& model,
                                             const std::vector<Eigen::Vector2d>& landmarks);

// The same from some of the vertices: points[i] is where vertex vertices[i] lies (at least 4
// for a 2.5D model, 2 for a 2D one). Used to start from another scheme's landmarks, e.g. dlib's
// iBUG-68 points that a model's scheme shares.
InitialEstimate initialEstimateFromPoints(const Model& model, const std::vector<int>& vertices,
                                          const std::vector<Eigen::Vector2d>& points);

// s0p scaled and moved into `box` by the box relation, then PnP (a 2D model: the similarity).
InitialEstimate initialEstimateFromBox(const Model& model, const cv::Rect2d& box);

// Detection + box; nullopt when the detector finds no face. `box`, when given, receives the
// detection used (the largest).
std::optional<InitialEstimate> detectInitialEstimate(const Model& model,
                                                     const FaceDetector& detector,
                                                     const cv::Mat& image, cv::Rect* box = nullptr);

}  // namespace aam25d
