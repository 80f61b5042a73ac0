#include "fitter/fit_description.h"

#include <cmath>
#include <string>

#include "common/error.h"
#include "common/warp_jacobian.h"
#include "fitter/internal/pose.h"

namespace aam25d {

std::string fitStatusName(FitStatus s) {
  switch (s) {
    case FitStatus::kConverged:
      return "converged";
    case FitStatus::kIterationLimit:
      return "iteration_limit";
    case FitStatus::kDiverged:
      return "diverged";
    case FitStatus::kNoFace:
      return "no_face";
  }
  return "unknown";
}

double pointRms(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  if (a.size() != b.size() || a.empty()) throw Error("pointRms: landmark counts differ");
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]).squaredNorm();
  return std::sqrt(sum / a.size());
}

FitResult describeFit(const Model& model, const Eigen::VectorXd& p, const RigidTransform& pose) {
  FitResult r;
  const RigidTransform offset = model.base_pose.inverse() * pose;
  r.p = p.size() ? p : Eigen::VectorXd::Zero(model.pdm.modeCount());
  r.q = poseVector(offset);
  r.s_psi = poseOffsetShape(model.pdm.s0, offset);
  r.landmarks = projectedPosedInstance(model, r.p, offset);
  const Eigen::VectorXd s = posedInstance(model, r.p, offset);
  const int v = model.pdm.vertexCount();
  r.shape_camera.resize(3, v);
  for (int k = 0; k < v; ++k)
    r.shape_camera.col(k) = model.base_pose.apply(Eigen::Vector3d(s[k], s[v + k], s[2 * v + k]));
  r.head_pose = headPoseOf(pose);
  return r;
}

}  // namespace aam25d
