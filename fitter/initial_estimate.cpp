#include "fitter/initial_estimate.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/pdm.h"
#include "fitter/pose.h"
#include "fitter/shape2d.h"

namespace aam25d {

BoxRelation boxRelationOf(const Model& model) {
  BoxRelation r;
  const Eigen::VectorXd& v = model.detector_box_relation;
  if (v.size() == 3) {
    r.dx = v[0];
    r.dy = v[1];
    r.width = v[2];
  }
  return r;
}

std::string defaultFaceCascadePath() {
  if (const char* env = std::getenv("AAM25D_FACE_CASCADE")) return env;
  return "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
}

FaceDetector::FaceDetector(const std::string& cascade_path) {
  if (!cascade_.load(cascade_path))
    throw Error(cascade_path, "cannot load the face detector cascade (Debian package opencv-data)");
}

std::vector<cv::Rect> FaceDetector::detect(const cv::Mat& image, int min_width) const {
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
    // The least-squares similarity x -> M x + t of the mean shape's subset onto the points
    // (M = [c -d; d c]), applied to the whole mean shape, whose similarity is then exact.
    Eigen::Vector2d from_mean = Eigen::Vector2d::Zero(), to_mean = Eigen::Vector2d::Zero();
    for (int i = 0; i < n; ++i) {
      from_mean += s0[vertices[i]] / n;
      to_mean += points[i] / n;
    }
    double c = 0, d = 0, norm = 0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d a = s0[vertices[i]] - from_mean, b = points[i] - to_mean;
      c += a.dot(b);
      d += a.x() * b.y() - a.y() * b.x();
      norm += a.squaredNorm();
    }
    if (!(norm > 0)) throw Error("initial estimate: the points coincide on the mean shape");
    Eigen::Matrix2d M;
    M << c / norm, -d / norm, d / norm, c / norm;
    std::vector<Eigen::Vector2d> placed;
    for (const Eigen::Vector2d& x : s0) placed.push_back(to_mean + M * (x - from_mean));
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

InitialEstimate initialEstimateFromBox(const Model& model, const cv::Rect2d& box) {
  const BoxRelation rel = boxRelationOf(model);
  std::vector<Eigen::Vector2d> s0p =
      model.is2d() ? shapeInstance2d(model.pdm2d, {}, Eigen::Vector4d::Zero())
                   : projectPoints(model.camera, model.base_pose,
                                   shapeInstance(model.pdm, Eigen::VectorXd()));
  Eigen::Vector2d lo = s0p[0], hi = s0p[0];
  for (const auto& p : s0p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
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
  return initialEstimateFromBox(model, cv::Rect2d(faces[0]));
}

}  // namespace aam25d
