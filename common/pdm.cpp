#include "common/pdm.h"

namespace aam25d {

Points3 shapeInstance(const ShapeModel& pdm, const Eigen::VectorXd& p) {
  if (p.size() == 0) return shapeToPoints(pdm.s0);
  return shapeToPoints(pdm.s0 + pdm.phi * p);
}

std::vector<Eigen::Vector2d> projectPoints(const Camera& camera, const RigidTransform& pose,
                                           const Points3& points) {
  std::vector<Eigen::Vector2d> out(points.cols());
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    out[i] = projectPoint(camera, pose.apply(points.col(i)));
  return out;
}

}  // namespace aam25d

#include <cmath>

#include "common/landmarks.h"

namespace aam25d {

double interPupillaryDistance(const Model& model) {
  if (model.is2d()) return std::nan("");  // a 2D model has no metric shape
  const auto groups = eyeLandmarkGroups(model.landmark_scheme, model.landmark_count);
  if (groups.size() != 2) return std::nan("");
  const Points3 s0 = shapeToPoints(model.pdm.s0);
  Eigen::Vector3d centre[2];
  for (int e = 0; e < 2; ++e) {
    centre[e].setZero();
    for (int i : groups[e]) centre[e] += s0.col(i);
    centre[e] /= static_cast<double>(groups[e].size());
  }
  return (centre[0] - centre[1]).norm();
}

}  // namespace aam25d
