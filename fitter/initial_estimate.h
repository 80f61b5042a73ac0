#pragma once
// The initial estimate of section 5: a face detection (Viola-Jones as in the paper, or dlib's
// HOG detector), the projected mean shape s0p placed in the detection box, and a PnP pose of the
// base mesh s0 against it (the paper uses POSIT), giving T_AAM = T0^-1 T_PnP (eq. 47). Also from
// given 2D landmarks or a given box.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/face_detector.h"
#include "common/model.h"
#include "fitter/fitter.h"

namespace aam25d {

// Where the landmarks lie relative to a detection box, in box widths: the landmarks' bounding
// box centre is box centre + (dx, dy) * box width, its width is width * box width.
struct BoxRelation {
  double dx = 0.0, dy = 0.0, width = 1.0;
};

// A detector's relation for iBUG's 68 points, used when the model has not measured its own:
// "haar" (OpenCV's frontal cascade) and "dlib" (dlib's HOG detector); Error for other names.
BoxRelation defaultBoxRelation(const std::string& detector);

// The relation the model stores for the detector (Model::box_relations, measured by
// aam25d-build on its training images), else the detector's default.
BoxRelation boxRelationOf(const Model& model, const std::string& detector);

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

// Measuring a relation on training images: the relation of the face whose landmarks are given
// to the largest detection that contains their bounding box's centre, or nullopt when none does.
std::optional<BoxRelation> boxRelationInImage(const FaceDetector& detector, const cv::Mat& image,
                                              const std::vector<Eigen::Vector2d>& landmarks);
// The per-component median of such relations; nullopt under 3 (too few to trust).
std::optional<BoxRelation> medianBoxRelation(const std::vector<BoxRelation>& relations);

// s0p scaled and moved into `box` by the relation, then PnP (a 2D model: the similarity).
InitialEstimate initialEstimateFromBox(const Model& model, const cv::Rect2d& box,
                                       const BoxRelation& relation);

// Detection + box with the model's relation for that detector; nullopt when the detector finds
// no face. `box`, when given, receives the detection used (the largest).
std::optional<InitialEstimate> detectInitialEstimate(const Model& model,
                                                     const FaceDetector& detector,
                                                     const cv::Mat& image, cv::Rect* box = nullptr);

}  // namespace aam25d
