#include "common/warp_jacobian.h"

#include <string>

#include "common/contour_slide.h"
#include "common/error.h"
#include "common/projection.h"

namespace aam25d {
namespace {

void checkShapeSize(const char* what, const Eigen::VectorXd& x, Eigen::Index expected) {
  if (x.size() != 0 && x.size() != expected)
    throw Error(std::string("warp jacobian: ") + what + " has " + std::to_string(x.size()) +
                " entries, expected " + std::to_string(expected));
}

// Camera-frame point of vertex k of a shape vector under the base pose.
Eigen::Vector3d cameraPoint(const RigidTransform& pose, const Eigen::VectorXd& s, int k, int v) {
  return pose.apply(Eigen::Vector3d(s[k], s[v + k], s[2 * v + k]));
}

// Eq. 5's rows for one point b: w x b + t as a matrix acting on (wx, wy, wz, tx, ty, tz).
Eigen::Matrix<double, 3, 6> poseRows(double X, double Y, double Z) {
  Eigen::Matrix<double, 3, 6> rows;
  rows << 0, Z, -Y, 1, 0, 0,  //
      -Z, 0, X, 0, 1, 0,      //
      Y, -X, 0, 0, 0, 1;
  return rows;
}

void checkModes(const ShapeModel& pdm, const Eigen::VectorXd& p) {
  if (p.size() != 0 && p.size() != pdm.modeCount())
    throw Error("warp jacobian: " + std::to_string(p.size()) + " shape parameters for " +
                std::to_string(pdm.modeCount()) + " modes");
}

}  // namespace

Eigen::MatrixXd poseBasis(const Eigen::VectorXd& s0, const Eigen::VectorXd& s_psi) {
  checkShapeSize("s_psi", s_psi, s0.size());
  const Eigen::Index v = s0.size() / 3;
  const Eigen::VectorXd b = s_psi.size() == 0 ? s0 : Eigen::VectorXd(s0 + s_psi);
  Eigen::MatrixXd psi = Eigen::MatrixXd::Zero(3 * v, 6);
  for (Eigen::Index k = 0; k < v; ++k) {
    const Eigen::Matrix<double, 3, 6> rows = poseRows(b[k], b[v + k], b[2 * v + k]);
    psi.row(k) = rows.row(0);
    psi.row(v + k) = rows.row(1);
    psi.row(2 * v + k) = rows.row(2);
  }
  return psi;
}

Eigen::VectorXd poseOffsetShape(const Eigen::VectorXd& s0, const RigidTransform& offset) {
  const Eigen::Index v = s0.size() / 3;
  Eigen::VectorXd s_psi(s0.size());
  for (Eigen::Index k = 0; k < v; ++k) {
    const Eigen::Vector3d X(s0[k], s0[v + k], s0[2 * v + k]);
    const Eigen::Vector3d d = offset.apply(X) - X;
    s_psi[k] = d.x();
    s_psi[v + k] = d.y();
    s_psi[2 * v + k] = d.z();
  }
  return s_psi;
}

Eigen::VectorXd pdmInstance(const ShapeModel& pdm, const Eigen::VectorXd& p,
                            const Eigen::VectorXd& q, const Eigen::VectorXd& s_psi) {
  checkShapeSize("s_psi", s_psi, pdm.s0.size());
  checkModes(pdm, p);
  if (q.size() != 0 && q.size() != 6) throw Error("warp jacobian: q must have 6 entries");
  Eigen::VectorXd s = pdm.s0;
  if (p.size() != 0) s += pdm.phi * p;
  if (q.size() != 0) s += poseBasis(pdm.s0, s_psi) * q;
  if (s_psi.size() != 0) s += s_psi;
  return s;
}

std::vector<Eigen::Vector2d> projectedShape(const Model& model, const Eigen::VectorXd& s) {
  const int v = model.pdm.vertexCount();
  std::vector<Eigen::Vector2d> out(v);
  for (int k = 0; k < v; ++k)
    out[k] = projectPoint(model.camera, cameraPoint(model.base_pose, s, k, v));
  return out;
}

std::vector<Eigen::Vector2d> projectedInstance(const Model& model, const Eigen::VectorXd& p,
                                               const Eigen::VectorXd& q,
                                               const Eigen::VectorXd& s_psi) {
  return projectedShape(model, pdmInstance(model.pdm, p, q, s_psi));
}

Eigen::Matrix<double, 2, 3> projectionJacobian(const Camera& camera, const Eigen::Vector3d& Xc) {
  const Eigen::VectorXd& D = camera.D;
  auto d = [&](int i) { return i < D.size() ? D[i] : 0.0; };
  const double k1 = d(0), k2 = d(1), p1 = d(2), p2 = d(3), k3 = d(4), k4 = d(5), k5 = d(6),
               k6 = d(7);
  const double iz = 1.0 / Xc.z();
  const double x = Xc.x() * iz, y = Xc.y() * iz;
  const double r2 = x * x + y * y;

  // Rational radial factor of distortNormalizedT and its derivative with respect to r2.
  const double num = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double den = 1 + r2 * (k4 + r2 * (k5 + r2 * k6));
  const double dnum = k1 + r2 * (2 * k2 + 3 * k3 * r2);
  const double dden = k4 + r2 * (2 * k5 + 3 * k6 * r2);
  const double radial = num / den;
  const double dradial = (dnum * den - num * dden) / (den * den);

  // d(xd, yd) / d(x, y); dr2/dx = 2x, dr2/dy = 2y.
  Eigen::Matrix2d J_dist;
  J_dist(0, 0) = radial + 2 * x * x * dradial + 2 * p1 * y + 6 * p2 * x;
  J_dist(0, 1) = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
  J_dist(1, 0) = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
  J_dist(1, 1) = radial + 2 * y * y * dradial + 6 * p1 * y + 2 * p2 * x;

  // d(x, y) / d(X, Y, Z) of the perspective division.
  Eigen::Matrix<double, 2, 3> J_norm;
  J_norm << iz, 0, -x * iz, 0, iz, -y * iz;

  // Pixels are the upper 2x2 of K applied to (xd, yd).
  Eigen::Matrix2d J_K;
  J_K << camera.K(0, 0), camera.K(0, 1), 0, camera.K(1, 1);
  return J_K * J_dist * J_norm;
}

VertexJacobians vertexJacobians(const Camera& camera, const RigidTransform& base_pose,
                                const ShapeModel& pdm, const Eigen::VectorXd& p,
                                const Eigen::VectorXd& q, const Eigen::VectorXd& s_psi) {
  const Eigen::VectorXd s = pdmInstance(pdm, p, q, s_psi);
  const Eigen::MatrixXd psi = poseBasis(pdm.s0, s_psi);
  const int v = pdm.vertexCount(), n = pdm.modeCount();
  VertexJacobians J;
  J.dp.resize(2 * v, n);
  J.dq.resize(2 * v, 6);
  for (int k = 0; k < v; ++k) {
    // d x_k / d X_k (PDM frame) = d proj / d Xc * R0; then the vertex's rows of Phi and Psi.
    const Eigen::Matrix<double, 2, 3> A =
        projectionJacobian(camera, cameraPoint(base_pose, s, k, v)) * base_pose.R;
    const Eigen::Index rows[3] = {k, v + k, 2 * v + k};
    Eigen::MatrixXd phi_k(3, n);
    Eigen::Matrix<double, 3, 6> psi_k;
    for (int r = 0; r < 3; ++r) {
      phi_k.row(r) = pdm.phi.row(rows[r]);
      psi_k.row(r) = psi.row(rows[r]);
    }
    J.dp.middleRows(2 * k, 2) = A * phi_k;
    J.dq.middleRows(2 * k, 2) = A * psi_k;
  }
  return J;
}

VertexJacobians vertexJacobians(const Model& model, const Eigen::VectorXd& p,
                                const Eigen::VectorXd& q, const Eigen::VectorXd& s_psi) {
  return vertexJacobians(model.camera, model.base_pose, model.pdm, p, q, s_psi);
}

namespace {

// offset(deformed + shifts) per vertex, shape vector layout.
Eigen::VectorXd posedShape(Eigen::VectorXd deformed, const RigidTransform& offset,
                           const std::vector<ContourShift>& shifts) {
  const Eigen::Index v = deformed.size() / 3;
  for (const ContourShift& c : shifts)
    for (int r = 0; r < 3; ++r) deformed[r * v + c.vertex] += c.shift[r];
  Eigen::VectorXd s(deformed.size());
  for (Eigen::Index k = 0; k < v; ++k) {
    const Eigen::Vector3d X =
        offset.apply(Eigen::Vector3d(deformed[k], deformed[v + k], deformed[2 * v + k]));
    s[k] = X.x();
    s[v + k] = X.y();
    s[2 * v + k] = X.z();
  }
  return s;
}

Eigen::VectorXd deformedShape(const ShapeModel& pdm, const Eigen::VectorXd& p) {
  checkModes(pdm, p);
  return p.size() ? Eigen::VectorXd(pdm.s0 + pdm.phi * p) : pdm.s0;
}

// The Jacobians of the posed shape `s` (posedShape of p's deformation), the contour shifts'
// derivatives included.
VertexJacobians posedJacobiansAt(const Camera& camera, const RigidTransform& base_pose,
                                 const ShapeModel& pdm, const RigidTransform& offset,
                                 const Eigen::VectorXd& s,
                                 const std::vector<ContourShift>& shifts) {
  const int v = pdm.vertexCount(), n = pdm.modeCount();
  VertexJacobians J;
  J.dp.resize(2 * v, n);
  J.dq.resize(2 * v, 6);
  Eigen::MatrixXd phi_k(3, n);
  std::vector<Eigen::Matrix<double, 2, 3>> A(v);
  for (int k = 0; k < v; ++k) {
    A[k] = projectionJacobian(camera, cameraPoint(base_pose, s, k, v)) * base_pose.R;
    for (int r = 0; r < 3; ++r) phi_k.row(r) = pdm.phi.row(r * v + k);
    J.dp.middleRows(2 * k, 2) = (A[k] * offset.R) * phi_k;
    J.dq.middleRows(2 * k, 2) = A[k] * poseRows(s[k], s[v + k], s[2 * v + k]);
  }
  for (const ContourShift& c : shifts)
    J.dq.middleRows(2 * c.vertex, 2) += A[c.vertex] * offset.R * c.d_shift_dq;
  return J;
}

}  // namespace

Eigen::VectorXd posedInstance(const ShapeModel& pdm, const Eigen::VectorXd& p,
                              const RigidTransform& offset) {
  return posedShape(deformedShape(pdm, p), offset, {});
}

Eigen::VectorXd posedInstance(const Model& model, const Eigen::VectorXd& p,
                              const RigidTransform& offset) {
  return posedShape(deformedShape(model.pdm, p), offset, contourShifts(model, offset));
}

std::vector<Eigen::Vector2d> projectedPosedInstance(const Model& model, const Eigen::VectorXd& p,
                                                    const RigidTransform& offset) {
  return projectedShape(model, posedInstance(model, p, offset));
}

VertexJacobians posedVertexJacobians(const Camera& camera, const RigidTransform& base_pose,
                                     const ShapeModel& pdm, const Eigen::VectorXd& p,
                                     const RigidTransform& offset) {
  return posedJacobiansAt(camera, base_pose, pdm, offset, posedInstance(pdm, p, offset), {});
}

VertexJacobians posedVertexJacobians(const Model& model, const Eigen::VectorXd& p,
                                     const RigidTransform& offset) {
  const std::vector<ContourShift> shifts = contourShifts(model, offset);
  const Eigen::VectorXd s = posedShape(deformedShape(model.pdm, p), offset, shifts);
  return posedJacobiansAt(model.camera, model.base_pose, model.pdm, offset, s, shifts);
}

WarpJacobians warpJacobians(const TextureFrame& frame, const VertexJacobians& vertex) {
  const Eigen::Index v = static_cast<Eigen::Index>(frame.vertices.size());
  if (vertex.dp.rows() != 2 * v || vertex.dq.rows() != 2 * v)
    throw Error("warp jacobian: vertex jacobians for " + std::to_string(vertex.dp.rows() / 2) +
                " vertices, the frame has " + std::to_string(v));
  const int N = frame.pixelCount();
  WarpJacobians J;
  J.dp.setZero(2 * N, vertex.dp.cols());
  J.dq.setZero(2 * N, 6);
  for (int i = 0; i < N; ++i) {
    // W_x depends only on the x_k and W_y only on the y_k (dW/dx_k = (w_k, 0)), so each pair
    // of rows is the weighted sum of the triangle vertices' row pairs.
    const Eigen::Vector3i& t = frame.triangles[frame.pixel_triangle[i]];
    for (int j = 0; j < 3; ++j) {
      const double w = frame.weights(j, i);
      J.dp.middleRows(2 * i, 2) += w * vertex.dp.middleRows(2 * t[j], 2);
      J.dq.middleRows(2 * i, 2) += w * vertex.dq.middleRows(2 * t[j], 2);
    }
  }
  return J;
}

}  // namespace aam25d
