#include "fitter/shape_start.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <string>

#include "common/camera.h"
#include "common/contour_slide.h"
#include "common/error.h"
#include "common/pdm.h"
#include "fitter/initial_estimate.h"
#include "fitter/internal/pose.h"
#include "fitter/internal/shape2d.h"

namespace aam25d {
namespace {

double squaredCost(const Eigen::VectorXd& r) { return r.allFinite() ? r.squaredNorm() : INFINITY; }

// The 2D AAM: the similarity and p alternate, each the exact minimiser with the other fixed.
InitialEstimate shapeStart2d(const Model& model, const std::vector<int>& vertices,
                             const std::vector<Eigen::Vector2d>& points, double noise_px) {
  const ShapeModel2D& pdm = model.pdm2d;
  const int v = pdm.vertexCount(), m = pdm.modeCount(), n = static_cast<int>(vertices.size());
  InitialEstimate est = initialEstimateFromPoints(model, vertices, points);
  Eigen::VectorXd p = Eigen::VectorXd::Zero(m);
  // The subset's rows of the modes and the mean, (x rows, then y rows).
  Eigen::MatrixXd phi(2 * n, m);
  Eigen::VectorXd mean(2 * n);
  for (int i = 0; i < n; ++i) {
    phi.row(i) = pdm.phi.row(vertices[i]);
    phi.row(n + i) = pdm.phi.row(v + vertices[i]);
    mean[i] = pdm.s0[vertices[i]];
    mean[n + i] = pdm.s0[v + vertices[i]];
  }
  const Eigen::MatrixXd normal = phi.transpose() * phi;
  Eigen::Vector4d q = est.similarity;
  for (int round = 0; round < 20; ++round) {
    // p given N: the points taken back into the shape frame, where the noise is noise / scale.
    const Similarity2d N = similarityOf(pdm, q);
    const double scale2 = N.A.determinant();
    if (!(scale2 > 0)) break;
    const Eigen::Matrix2d Ainv = N.A.inverse();
    Eigen::VectorXd back(2 * n);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d y = Ainv * (points[i] - N.t);
      back[i] = y.x();
      back[n + i] = y.y();
    }
    Eigen::MatrixXd H = normal;
    const double noise2 = noise_px * noise_px / scale2;
    for (int j = 0; j < m; ++j) H(j, j) += noise2 / pdm.variances[j];
    const Eigen::VectorXd next = H.ldlt().solve(phi.transpose() * (back - mean));
    // N given p: the least-squares similarity of the instance's subset onto the points.
    const std::vector<Eigen::Vector2d> shape = shapeInstance2d(pdm, next, Eigen::Vector4d::Zero());
    std::vector<Eigen::Vector2d> subset;
    for (int k : vertices) subset.push_back(shape[k]);
    const Similarity2d M = similarityOnto(subset, points);
    std::vector<Eigen::Vector2d> placed;
    for (const Eigen::Vector2d& x : shape) placed.push_back(M.apply(x));
    const Eigen::Vector4d next_q = shapeParameters2d(pdm, placed, false).q;
    const double change = (next - p).norm() + (next_q - q).norm();
    p = next;
    q = next_q;
    if (change < 1e-9 * (1 + q.norm())) break;
  }
  est.similarity = q;
  est.p = p;
  return est;
}

}  // namespace

Eigen::VectorXd shapeStartResiduals(const Model& model, const std::vector<int>& vertices,
                                    const std::vector<Eigen::Vector2d>& points, double noise_px,
                                    const RigidTransform& pose, const Eigen::VectorXd& p,
                                    Eigen::MatrixXd* J) {
  const ShapeModel& pdm = model.pdm;
  const int v = pdm.vertexCount(), m = pdm.modeCount(), n = static_cast<int>(vertices.size());
  const double fx = model.camera.K(0, 0), fy = model.camera.K(1, 1);
  Eigen::VectorXd s = pdm.s0 + pdm.phi * p;
  // Contour vertices slide to the silhouette of the pose (common/contour_slide.h): the camera
  // centre in the PDM frame is pose^-1(0) = -R^T t, and under the increment (exp([w]x) R,
  // t + dt) it moves by -R^T (dt + [t]x w) to first order.
  Eigen::Matrix<double, 3, 6> d_camera;
  d_camera << -pose.R.transpose() * crossMatrix(pose.t), -pose.R.transpose();
  const std::vector<ContourShift> shifts =
      contourShifts(model.contour_curves, -pose.R.transpose() * pose.t, d_camera);
  std::vector<const ContourShift*> shift_of(v, nullptr);
  for (const ContourShift& c : shifts) {
    shift_of[c.vertex] = &c;
    for (int a = 0; a < 3; ++a) s[a * v + c.vertex] += c.shift[a];
  }
  Eigen::VectorXd r(2 * n + m);
  if (J) J->setZero(2 * n + m, 6 + m);
  for (int i = 0; i < n; ++i) {
    const int k = vertices[i];
    const Eigen::Vector3d Y(s[k], s[v + k], s[2 * v + k]);
    const Eigen::Vector3d RY = pose.R * Y;
    const Eigen::Vector3d X = RY + pose.t;
    // The points are compared undistorted, where the projection is a plain pinhole.
    const Eigen::Vector2d xn = pixelToNormalized(model.camera, points[i]);
    r[2 * i] = fx * (X.x() / X.z() - xn.x()) / noise_px;
    r[2 * i + 1] = fy * (X.y() / X.z() - xn.y()) / noise_px;
    if (!J) continue;
    Eigen::Matrix<double, 2, 3> dproj;
    dproj << fx / X.z(), 0, -fx * X.x() / (X.z() * X.z()), 0, fy / X.z(),
        -fy * X.y() / (X.z() * X.z());
    dproj /= noise_px;
    Eigen::Matrix3Xd dY(3, m);
    dY.row(0) = pdm.phi.row(k);
    dY.row(1) = pdm.phi.row(v + k);
    dY.row(2) = pdm.phi.row(2 * v + k);
    J->block(2 * i, 0, 2, 3) = -dproj * crossMatrix(RY);  // exp([w]x) R Y ~ R Y + w x R Y
    J->block(2 * i, 3, 2, 3) = dproj;
    J->block(2 * i, 6, 2, m) = dproj * pose.R * dY;
    if (shift_of[k]) J->block(2 * i, 0, 2, 6) += dproj * pose.R * shift_of[k]->d_shift_dq;
  }
  for (int j = 0; j < m; ++j) {
    const double sd = std::sqrt(pdm.variances[j]);
    r[2 * n + j] = p[j] / sd;
    if (J) (*J)(2 * n + j, 6 + j) = 1.0 / sd;
  }
  return r;
}

InitialEstimate initialEstimateWithShape(const Model& model, const std::vector<int>& vertices,
                                         const std::vector<Eigen::Vector2d>& points,
                                         double noise_px) {
  if (!(noise_px > 0) || !std::isfinite(noise_px))
    throw Error("initial estimate: the landmark noise must be positive and finite, not " +
                std::to_string(noise_px));
  if (model.is2d()) return shapeStart2d(model, vertices, points, noise_px);
  // The mean shape's pose (and the argument checks), then Levenberg-Marquardt on pose and shape.
  InitialEstimate est = initialEstimateFromPoints(model, vertices, points);
  const int m = model.pdm.modeCount();
  RigidTransform pose = est.pose;
  Eigen::VectorXd p = Eigen::VectorXd::Zero(m);
  Eigen::MatrixXd J;
  Eigen::VectorXd r = shapeStartResiduals(model, vertices, points, noise_px, pose, p, &J);
  double cost = squaredCost(r), damping = 1e-3;
  for (int iteration = 0; iteration < 50 && std::isfinite(cost); ++iteration) {
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    Eigen::MatrixXd H = JtJ;
    H.diagonal() += damping * JtJ.diagonal().cwiseMax(1e-9);
    const Eigen::VectorXd step = -H.ldlt().solve(g);
    RigidTransform next_pose = pose;
    next_pose.R = rotationFromVector(step.head<3>()) * pose.R;
    next_pose.t = pose.t + step.segment<3>(3);
    const Eigen::VectorXd next_p = p + step.tail(m);
    Eigen::MatrixXd next_J;
    const Eigen::VectorXd next_r =
        shapeStartResiduals(model, vertices, points, noise_px, next_pose, next_p, &next_J);
    const double next_cost = squaredCost(next_r);
    if (next_cost < cost) {
      const bool settled = cost - next_cost < 1e-10 * cost;
      pose = next_pose, p = next_p, r = next_r, J = next_J, cost = next_cost;
      damping = std::max(damping / 3, 1e-9);
      if (settled) break;
    } else {
      damping *= 4;
      if (damping > 1e8) break;
    }
  }
  // A face behind the camera at any point means the solve left the valid region: keep the
  // mean shape's pose.
  const Points3 shape = shapeInstance(model.pdm, p);
  for (int k : vertices)
    if ((pose.R * shape.col(k) + pose.t).z() <= 0) return est;
  est.pose = pose;
  est.p = p;
  return est;
}

}  // namespace aam25d
