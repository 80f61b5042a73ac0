#include "common/contour_slide.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <utility>

#include "common/landmark_schemes.h"

namespace aam25d {
namespace {

Eigen::Vector3d curveTangent(const ContourCurve& c, double phi) {
  return -c.lateral * std::sin(phi) * c.outward + c.depth * std::cos(phi) * c.forward;
}

// Linear interpolation of the (height, depth) pairs, sorted by height, clamped at the ends.
double interpolated(const std::vector<std::pair<double, double>>& table, double h) {
  if (h <= table.front().first) return table.front().second;
  if (h >= table.back().first) return table.back().second;
  for (size_t i = 1; i < table.size(); ++i) {
    if (h > table[i].first) continue;
    const auto& [h0, z0] = table[i - 1];
    const auto& [h1, z1] = table[i];
    return h1 > h0 ? z0 + (z1 - z0) * (h - h0) / (h1 - h0) : std::max(z0, z1);
  }
  return table.back().second;
}

}  // namespace

Eigen::Vector3d curvePoint(const ContourCurve& c, double phi) {
  return c.centre + c.lateral * std::cos(phi) * c.outward + c.depth * std::sin(phi) * c.forward;
}

double silhouetteAngle(const ContourCurve& c, const Eigen::Vector3d& camera_centre,
                       Eigen::RowVector3d* d_angle) {
  if (d_angle) d_angle->setZero();
  const double phi = silhouetteAngleOf(c, camera_centre.data());
  const Eigen::Vector3d r = camera_centre - c.centre;
  const double u = r.dot(c.outward) / c.lateral, w = r.dot(c.forward) / c.depth;
  const double rho2 = u * u + w * w;
  const bool clamped = phi >= kContourMaxForwardAngle ||
                       phi <= c.base_angle - kContourMaxBackwardAngle || !(rho2 > 1 + 1e-9);
  if (d_angle && !clamped) {
    // Implicit differentiation of u cos phi + w sin phi = 1: its phi-derivative is
    // sqrt(rho^2 - 1) at the root taken.
    const Eigen::Vector3d n =
        std::cos(phi) / c.lateral * c.outward + std::sin(phi) / c.depth * c.forward;
    *d_angle = -n.transpose() / std::sqrt(rho2 - 1);
  }
  return phi;
}

Points3 slidShape(const std::vector<ContourCurve>& curves, Points3 shape,
                  const RigidTransform& pose) {
  const Eigen::Vector3d camera = pose.inverse().t;
  for (const ContourCurve& c : curves) {
    Eigen::Vector3d shift;
    contourShiftOf(c, camera.data(), shift.data());
    shape.col(c.vertex) += shift;
  }
  return shape;
}

Eigen::Vector3d cameraCentreInPdm(const Model& model) { return model.base_pose.inverse().t; }

std::vector<ContourShift> contourShifts(const Model& model, const RigidTransform& offset) {
  if (model.contour_curves.empty()) return {};
  const Eigen::Vector3d camera_pdm = cameraCentreInPdm(model);
  // The camera centre in the frame the curves live in (before the offset), and its derivative
  // with respect to the increment: offset^-1(inc^-1(C)), inc^-1(C) = C - t - w x C to first order.
  const Eigen::Vector3d camera = offset.inverse().apply(camera_pdm);
  Eigen::Matrix<double, 3, 6> d_camera;
  d_camera.leftCols<3>() = offset.R.transpose() * crossMatrix(camera_pdm);
  d_camera.rightCols<3>() = -offset.R.transpose();
  return contourShifts(model.contour_curves, camera, d_camera);
}

std::vector<ContourShift> contourShifts(const std::vector<ContourCurve>& curves,
                                        const Eigen::Vector3d& camera,
                                        const Eigen::Matrix<double, 3, 6>& d_camera) {
  std::vector<ContourShift> out;
  for (const ContourCurve& c : curves) {
    Eigen::RowVector3d d_angle;
    const double phi = silhouetteAngle(c, camera, &d_angle);
    ContourShift s;
    s.vertex = c.vertex;
    s.shift = curvePoint(c, phi) - curvePoint(c, c.base_angle);
    s.d_shift_dq = curveTangent(c, phi) * (d_angle * d_camera);
    out.push_back(s);
  }
  return out;
}

void placeCurve(const Eigen::Vector3d& vertex, const Eigen::Vector3d& camera, ContourCurve* c) {
  // The angle moves the centre and the centre the angle: a few rounds, as the angle is small
  // and settles at once.
  c->base_angle = 0;
  for (int round = 0; round < 8; ++round) {
    c->centre = vertex - c->lateral * std::cos(c->base_angle) * c->outward -
                c->depth * std::sin(c->base_angle) * c->forward;
    c->base_angle = silhouetteAngleOf(*c, camera.data(), false);
  }
  c->centre = vertex - c->lateral * std::cos(c->base_angle) * c->outward -
              c->depth * std::sin(c->base_angle) * c->forward;
}

std::vector<ContourCurve> contourCurvesOf(const Model& model, double depth_scale) {
  const int v = model.pdm.vertexCount();
  if (model.is2d() || v < 3) return {};
  const LandmarkScheme* scheme = findLandmarkScheme(model.landmark_scheme, v);
  if (!scheme || scheme->contour.size() < 3) return {};
  Eigen::Matrix3Xd P(3, v);
  for (int k = 0; k < v; ++k)
    P.col(k) << model.pdm.s0[k], model.pdm.s0[v + k], model.pdm.s0[2 * v + k];
  const Eigen::Vector3d mean = P.rowwise().mean();
  const Eigen::Matrix3Xd centred = P.colwise() - mean;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(centred * centred.transpose());
  Eigen::Vector3d forward = eig.eigenvectors().col(0);  // thinnest axis: the face's normal
  const Eigen::Vector3d camera = cameraCentreInPdm(model);
  if (forward.dot(camera - mean) < 0) forward = -forward;
  const Eigen::Vector3d chord = P.col(scheme->contour.back()) - P.col(scheme->contour.front());
  const Eigen::Vector3d lateral_axis = (chord - chord.dot(forward) * forward).normalized();
  const Eigen::Vector3d up = forward.cross(lateral_axis).normalized();

  double half_width = 0;
  for (int k : scheme->contour)
    half_width = std::max(half_width, std::abs(centred.col(k).dot(lateral_axis)));
  if (!(half_width > 0)) return {};
  // The face's front at each height: the depth of the points on its midline.
  std::vector<std::pair<double, double>> front;
  for (int k = 0; k < v; ++k)
    if (std::abs(centred.col(k).dot(lateral_axis)) < 0.1 * half_width)
      front.emplace_back(centred.col(k).dot(up), centred.col(k).dot(forward));
  if (front.empty()) return {};
  std::sort(front.begin(), front.end());

  std::vector<ContourCurve> curves;
  for (int k : scheme->contour) {
    const double lateral = centred.col(k).dot(lateral_axis);
    if (std::abs(lateral) < 0.1 * half_width) continue;
    ContourCurve c;
    c.vertex = k;
    c.outward = lateral > 0 ? lateral_axis : Eigen::Vector3d(-lateral_axis);
    c.forward = forward;
    c.lateral = std::abs(lateral);
    const double ahead = interpolated(front, centred.col(k).dot(up)) - centred.col(k).dot(forward);
    c.depth = depth_scale * std::max(ahead, 0.2 * c.lateral);
    placeCurve(P.col(k), camera, &c);
    curves.push_back(c);
  }
  return curves;
}

}  // namespace aam25d
