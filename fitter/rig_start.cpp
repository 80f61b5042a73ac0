#include "fitter/rig_start.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/pdm.h"

namespace aam25d {

InitialEstimate startInCamera1(const InitialEstimate& in_view, const RigView& view) {
  InitialEstimate out = in_view;
  out.pose = view.camera1_to_view.inverse() * in_view.pose;
  out.anchors = {};  // pixels of the view, not of camera 1
  return out;
}

Eigen::Vector3d triangulateInRig(const std::vector<RigView>& views,
                                 const std::vector<Eigen::Vector2d>& pixels,
                                 const std::vector<bool>& seen) {
  // Each view's ray: x_n ~ [R | t] X with x_n the undistorted normalised point; two rows of the
  // cross product x_n x (R X + t) = 0 per view.
  Eigen::MatrixXd A(2 * views.size(), 4);
  int rows = 0;
  for (size_t k = 0; k < views.size(); ++k) {
    if (!seen[k]) continue;
    const Camera& c = views[k].camera;
    const double yd = (pixels[k].y() - c.K(1, 2)) / c.K(1, 1);
    const Eigen::Vector2d xd((pixels[k].x() - c.K(0, 2) - c.K(0, 1) * yd) / c.K(0, 0), yd);
    const Eigen::Vector2d xn = undistortNormalized(c.D, xd);
    Eigen::Matrix<double, 3, 4> P;
    P << views[k].camera1_to_view.R, views[k].camera1_to_view.t;
    A.row(rows++) = xn.x() * P.row(2) - P.row(0);
    A.row(rows++) = xn.y() * P.row(2) - P.row(1);
  }
  if (rows < 4) throw Error("a triangulation needs two views of the point");
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A.topRows(rows), Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  return X.head<3>() / X[3];
}

InitialEstimate startFromViewLandmarks(const Model& model, const std::vector<RigView>& views,
                                       const std::vector<std::vector<Eigen::Vector2d>>& landmarks) {
  const int v = model.vertexCount();
  std::vector<bool> seen(views.size(), false);
  int with = 0;
  for (size_t k = 0; k < views.size(); ++k) {
    if (landmarks[k].empty()) continue;
    if (static_cast<int>(landmarks[k].size()) != v)
      throw Error("view " + std::to_string(k + 1) + " has " + std::to_string(landmarks[k].size()) +
                  " landmarks; the model has " + std::to_string(v));
    seen[k] = true;
    ++with;
  }
  if (with < 2) throw Error("a start from triangulated landmarks needs two views with landmarks");
  Eigen::Matrix3Xd X(3, v);
  std::vector<Eigen::Vector2d> pixels(views.size());
  for (int i = 0; i < v; ++i) {
    for (size_t k = 0; k < views.size(); ++k)
      if (seen[k]) pixels[k] = landmarks[k][i];
    X.col(i) = triangulateInRig(views, pixels, seen);
  }

  const ShapeModel& pdm = model.pdm;
  const int n = pdm.modeCount();
  Eigen::VectorXd p = Eigen::VectorXd::Zero(n);
  InitialEstimate start;
  auto placeShape = [&] {
    const Eigen::Matrix4d T = Eigen::umeyama(shapeInstance(pdm, p), X, false);
    start.pose.R = T.topLeftCorner<3, 3>();
    start.pose.t = T.topRightCorner<3, 1>();
  };
  for (int round = 0; round < 2; ++round) {
    placeShape();
    // The points in the PDM frame, as the PDM's (X1..Xv, Y1..Yv, Z1..Zv) vector.
    const Eigen::Matrix3Xd local = start.pose.R.transpose() * (X.colwise() - start.pose.t);
    Eigen::VectorXd y(3 * v);
    for (int i = 0; i < v; ++i)
      for (int a = 0; a < 3; ++a) y[a * v + i] = local(a, i);
    const Eigen::VectorXd d = y - pdm.s0;
    const Eigen::VectorXd proj = pdm.phi.transpose() * d;
    const double residual = std::max(1e-6, (d - pdm.phi * proj).squaredNorm() / (3.0 * v));
    for (int j = 0; j < n; ++j) {
      const double sd = std::sqrt(pdm.variances[j]);
      p[j] =
          std::clamp(proj[j] * pdm.variances[j] / (pdm.variances[j] + residual), -3 * sd, 3 * sd);
    }
  }
  placeShape();
  start.p = p;
  return start;
}

InitialEstimate startAtDepth(const Model& sized, const InitialEstimate& start, double ratio) {
  const ShapeModel& pdm = sized.pdm;
  const int n = pdm.modeCount();
  InitialEstimate out = start;
  out.p = Eigen::VectorXd::Zero(n);
  if (start.p.size() == n || start.p.size() == n - 1)
    out.p.head(start.p.size()) = start.p;
  else if (start.p.size() != 0)
    throw Error("the start's shape parameters do not fit the model");
  // The shape about its centroid c grows by `ratio` along the size mode; the centroid itself,
  // at R c + t in camera 1's frame, moves to `ratio` times that, as the whole face does.
  const Points3 shape = shapeInstance(pdm, out.p);
  const Eigen::Vector3d c = shape.rowwise().mean();
  const int v = pdm.vertexCount();
  Eigen::VectorXd centred(3 * v);
  for (int a = 0; a < 3; ++a) centred.segment(a * v, v) = (shape.row(a).array() - c[a]).matrix();
  out.p[n - 1] += (ratio - 1) * pdm.phi.col(n - 1).dot(centred);
  const Eigen::Vector3d centre = start.pose.R * c + start.pose.t;
  out.pose.t += (ratio - 1) * centre;
  return out;
}

}  // namespace aam25d
