#include "fitter/initial_estimate.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/pdm.h"
#include "common/statistics.h"
#include "fitter/internal/pose.h"
#include "fitter/internal/shape2d.h"

namespace aam25d {

namespace {

// The corners (min, max) of the points' bounding box; the points must not be empty.
std::pair<Eigen::Vector2d, Eigen::Vector2d> boundingBox(
    const std::vector<Eigen::Vector2d>& points) {
  Eigen::Vector2d lo = points[0], hi = points[0];
  for (const Eigen::Vector2d& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return {lo, hi};
}

}  // namespace

BoxRelation defaultBoxRelation(const std::string& detector) {
  // dlib's 68-point predictor's landmarks against each detector's box, medians on IMM's 180
  // images and on every 5th frame of the talking-face video (haar: dy 0.161 / 0.187, width
  // 0.786 / 0.769; dlib: dy 0.103 / 0.128, width 0.898 / 0.846): the two sets' means, dx 0 by
  // the face's symmetry (the video's -0.05 is its speaker's head turn).
  if (detector == "haar") return {0.0, 0.174, 0.778};
  if (detector == "dlib") return {0.0, 0.116, 0.872};
  throw Error("no box relation for the face detector '" + detector + "' (haar or dlib)");
}

BoxRelation boxRelationOf(const Model& model, const std::string& detector) {
  BoxRelation r = defaultBoxRelation(detector);
  const auto it = model.box_relations.find(detector);
  if (it != model.box_relations.end() && it->second.size() == 3) {
    r.dx = it->second[0];
    r.dy = it->second[1];
    r.width = it->second[2];
  }
  return r;
}

std::optional<BoxRelation> boxRelationInImage(const FaceDetector& detector, const cv::Mat& image,
                                              const std::vector<Eigen::Vector2d>& landmarks) {
  if (landmarks.empty()) return std::nullopt;
  const auto [lo, hi] = boundingBox(landmarks);
  const Eigen::Vector2d centre = 0.5 * (lo + hi);
  for (const cv::Rect& box : detector.detect(image)) {
    if (!box.contains(cv::Point(int(centre.x()), int(centre.y())))) continue;
    return BoxRelation{(centre.x() - (box.x + 0.5 * box.width)) / box.width,
                       (centre.y() - (box.y + 0.5 * box.height)) / box.width,
                       (hi.x() - lo.x()) / box.width};
  }
  return std::nullopt;
}

std::optional<BoxRelation> medianBoxRelation(const std::vector<BoxRelation>& relations) {
  if (relations.size() < 3) return std::nullopt;
  std::vector<double> dx, dy, width;
  for (const BoxRelation& r : relations) {
    dx.push_back(r.dx);
    dy.push_back(r.dy);
    width.push_back(r.width);
  }
  return BoxRelation{median(dx), median(dy), median(width)};
}

InitialEstimate initialEstimateFromLandmarks(const Model& model,
                                             const std::vector<Eigen::Vector2d>& landmarks) {
  const int v = model.vertexCount();
  if (static_cast<int>(landmarks.size()) != v)
    throw Error("initial estimate: " + std::to_string(landmarks.size()) +
                " landmarks for a model of " + std::to_string(v));
  std::vector<int> all(v);
  for (int k = 0; k < v; ++k) all[k] = k;
  return initialEstimateFromPoints(model, all, landmarks);
}

InitialEstimate initialEstimateFromPoints(const Model& model, const std::vector<int>& vertices,
                                          const std::vector<Eigen::Vector2d>& points) {
  const int v = model.vertexCount();
  const int n = static_cast<int>(vertices.size());
  if (static_cast<int>(points.size()) != n)
    throw Error("initial estimate: " + std::to_string(points.size()) + " points for " +
                std::to_string(n) + " vertices");
  if (n < (model.is2d() ? 2 : 4))
    throw Error("initial estimate: " + std::to_string(n) +
                " points are too few to place the model");
  for (int i = 0; i < n; ++i) {
    if (vertices[i] < 0 || vertices[i] >= v)
      throw Error("initial estimate: vertex " + std::to_string(vertices[i]) + " out of range");
    if (!points[i].allFinite()) throw Error("initial estimate: a landmark is not finite");
  }
  if (model.is2d()) {
    if (n == v)
      return InitialEstimate::fromSimilarity(shapeParameters2d(model.pdm2d, points, false).q);
    const std::vector<Eigen::Vector2d> s0 =
        shapeInstance2d(model.pdm2d, Eigen::VectorXd(), Eigen::Vector4d::Zero());
    // The least-squares similarity of the mean shape's subset onto the points, applied to the
    // whole mean shape, whose similarity is then exact.
    std::vector<Eigen::Vector2d> subset;
    for (int k : vertices) subset.push_back(s0[k]);
    Similarity2d M;
    try {
      M = similarityOnto(subset, points);
    } catch (const Error&) {
      throw Error("initial estimate: the points coincide on the mean shape");
    }
    std::vector<Eigen::Vector2d> placed;
    for (const Eigen::Vector2d& x : s0) placed.push_back(M.apply(x));
    return InitialEstimate::fromSimilarity(shapeParameters2d(model.pdm2d, placed, false).q);
  }
  const Points3 s0 = shapeInstance(model.pdm, Eigen::VectorXd());
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  std::vector<Eigen::Vector2d> s0p_used;
  const std::vector<Eigen::Vector2d> s0p = projectPoints(model.camera, model.base_pose, s0);
  for (int i = 0; i < n; ++i) {
    const int k = vertices[i];
    object.emplace_back(s0(0, k), s0(1, k), s0(2, k));
    image.emplace_back(points[i].x(), points[i].y());
    s0p_used.push_back(s0p[k]);
  }
  cv::Mat K, D;
  cv::eigen2cv(model.camera.K, K);
  cv::eigen2cv(model.camera.D, D);
  // Start from the base pose scaled to the points' spread: robust where EPnP is not (e.g.
  // nearly planar point sets), then refine.
  auto spread = [](const std::vector<Eigen::Vector2d>& pts) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : pts) mean += p;
    mean /= pts.size();
    double s = 0;
    for (const auto& p : pts) s += (p - mean).squaredNorm();
    return std::make_pair(mean, std::sqrt(s / pts.size()));
  };
  const auto [c0, r0] = spread(s0p_used);
  const auto [c1, r1] = spread(points);
  RigidTransform guess = model.base_pose;
  guess.t *= r0 / std::max(r1, 1e-6);
  const Eigen::Vector2d n1 = pixelToNormalized(model.camera, c1);
  const Eigen::Vector2d n0 = pixelToNormalized(model.camera, c0);
  guess.t.x() += (n1.x() - n0.x()) * guess.t.z();
  guess.t.y() += (n1.y() - n0.y()) * guess.t.z();
  cv::Mat rvec, tvec;
  cv::Mat R;
  cv::eigen2cv(guess.R, R);
  cv::Rodrigues(R, rvec);
  cv::eigen2cv(Eigen::Vector3d(guess.t), tvec);
  cv::solvePnP(object, image, K, D, rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  Eigen::Vector3d w, t;
  cv::cv2eigen(rvec, w);
  cv::cv2eigen(tvec, t);
  InitialEstimate est;
  est.pose = {rotationFromVector(w), t};
  if (!est.pose.R.allFinite() || !est.pose.t.allFinite() || est.pose.t.z() <= 0) est.pose = guess;
  return est;
}

InitialEstimate initialEstimateFromBox(const Model& model, const cv::Rect2d& box,
                                       const BoxRelation& rel) {
  std::vector<Eigen::Vector2d> s0p =
      model.is2d() ? shapeInstance2d(model.pdm2d, {}, Eigen::Vector4d::Zero())
                   : projectPoints(model.camera, model.base_pose,
                                   shapeInstance(model.pdm, Eigen::VectorXd()));
  const auto [lo, hi] = boundingBox(s0p);
  const Eigen::Vector2d centre = 0.5 * (lo + hi);
  const double scale = rel.width * box.width / std::max(1e-6, hi.x() - lo.x());
  const Eigen::Vector2d target(box.x + 0.5 * box.width + rel.dx * box.width,
                               box.y + 0.5 * box.height + rel.dy * box.width);
  for (auto& p : s0p) p = target + scale * (p - centre);
  return initialEstimateFromLandmarks(model, s0p);
}

std::optional<InitialEstimate> detectInitialEstimate(const Model& model,
                                                     const FaceDetector& detector,
                                                     const cv::Mat& image, cv::Rect* box) {
  const std::vector<cv::Rect> faces = detector.detect(image);
  if (faces.empty()) return std::nullopt;
  if (box) *box = faces[0];
  return initialEstimateFromBox(model, cv::Rect2d(faces[0]), boxRelationOf(model, detector.name()));
}

}  // namespace aam25d
