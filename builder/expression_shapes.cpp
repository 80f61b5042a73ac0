#include "builder/expression_shapes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "builder/pdm_landmark_fit.h"
#include "common/error.h"
#include "common/image_file.h"
#include "datasets/image_folder.h"
#include "datasets/landmark_io.h"

namespace aam25d {
namespace {

double reprojectionError(const Camera& camera, const RigidTransform& pose, const Points3& shape,
                         const std::vector<Eigen::Vector2d>& landmarks, int i) {
  const Eigen::Vector3d X = pose.apply(shape.col(i));
  if (!(X.z() > 0)) return std::numeric_limits<double>::infinity();
  return (projectPoint(camera, X) - landmarks[i]).norm();
}

// The pose of `shape` that best reprojects the points in `use` (pdm_landmark_fit.h).
RigidTransform posePoints(const Points3& shape, const Camera& camera, const Landmarks2D& landmarks,
                          const std::vector<int>& use) {
  Eigen::VectorXd weights = Eigen::VectorXd::Zero(shape.cols());
  for (int i : use) weights[i] = 1;
  return poseFromLandmarks(camera, shape, landmarks, weights);
}

}  // namespace

LiftedShape liftOntoDepth(const Points3& shape, const Camera& camera, const Landmarks2D& observed,
                          const std::vector<bool>& contour) {
  const std::vector<Eigen::Vector2d>& landmarks = observed.points;
  const int v = static_cast<int>(shape.cols());
  if (static_cast<int>(landmarks.size()) != v)
    throw Error(std::to_string(landmarks.size()) + " landmarks for a shape of " +
                std::to_string(v) + " points");
  std::vector<int> fixed;
  for (int i = 0; i < v; ++i)
    if (i >= static_cast<int>(contour.size()) || !contour[i]) fixed.push_back(i);
  if (fixed.size() < 6) throw Error("fewer than 6 points off the contour to pose the face");
  // Posed again on the points that kept their place, until they stay the same: a moved mouth
  // tilts the first pose, so its points are only found once the pose rests on the rest.
  std::vector<int> kept = fixed;
  RigidTransform pose;
  for (int round = 0; round < 10; ++round) {
    pose = posePoints(shape, camera, observed, kept);
    std::vector<double> errors;
    for (int i : fixed) errors.push_back(reprojectionError(camera, pose, shape, landmarks, i));
    std::vector<double> sorted = errors;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double bound = 2 * sorted[sorted.size() / 2];
    std::vector<int> next;
    for (size_t k = 0; k < fixed.size(); ++k)
      if (errors[k] <= bound) next.push_back(fixed[k]);
    if (next.size() < 6) throw Error("fewer than 6 points kept their place to pose the face");
    if (next == kept) break;
    kept = std::move(next);
  }
  LiftedShape out;
  out.pose = pose;
  out.pose_points = static_cast<int>(kept.size());
  out.shape.resize(3, v);
  for (int i = 0; i < v; ++i) {
    const double depth = pose.apply(shape.col(i)).z();
    if (!(depth > 0)) throw Error("the posed face lies behind the camera");
    const Eigen::Vector2d ray = pixelToNormalized(camera, landmarks[i]);
    out.shape.col(i) = depth * Eigen::Vector3d(ray.x(), ray.y(), 1);
  }
  double sum = 0;
  for (int i : kept) sum += std::pow(reprojectionError(camera, pose, shape, landmarks, i), 2);
  out.pose_rms_px = std::sqrt(sum / kept.size());
  return out;
}

std::vector<LiftedShape> liftOtherViews(const std::string& dir, const std::vector<int>& views,
                                        const std::vector<MultiviewSubject>& subjects,
                                        const MultiviewResult& result,
                                        const std::vector<bool>& contour,
                                        std::vector<std::string>* warnings) {
  const std::set<int> rigid(views.begin(), views.end());
  std::vector<LiftedShape> lifted;
  for (const std::string& image : listImages(dir)) {
    const int view = multiviewViewOf(image);
    if (view < 0 || rigid.count(view)) continue;
    const std::string person = multiviewPersonOf(image);
    const auto subject = std::find_if(subjects.begin(), subjects.end(),
                                      [&](const auto& s) { return s.name == person; });
    if (subject == subjects.end()) continue;
    const std::optional<std::string> lm_path = findLandmarkFile(image);
    if (!lm_path) {
      warnings->push_back(image + ": no landmark file beside it; not lifted to a 3D shape");
      continue;
    }
    const int s = static_cast<int>(subject - subjects.begin());
    const Landmarks2D lm = readLandmarks(*lm_path, static_cast<int>(result.shapes[s].cols()));
    const cv::Mat pixels = readImageFile(image, ImageMode::kGrey);
    if (pixels.cols != result.camera.width || pixels.rows != result.camera.height)
      throw Error(image, "is " + std::to_string(pixels.cols) + "x" + std::to_string(pixels.rows) +
                             ", the person's other views " + std::to_string(result.camera.width) +
                             "x" + std::to_string(result.camera.height));
    try {
      LiftedShape l = liftOntoDepth(result.shapes[s], result.camera, lm, contour);
      l.image = image;
      l.subject = s;
      lifted.push_back(std::move(l));
    } catch (const Error& e) {
      throw Error(image, std::string("cannot lift its landmarks onto 3D: ") + e.what());
    }
  }
  return lifted;
}

}  // namespace aam25d
