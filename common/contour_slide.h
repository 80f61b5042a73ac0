#pragma once
// Contour landmarks that slide with the head's pose (issue 40). A jaw-line landmark marks where
// the line of sight grazes the cheek, not a fixed point of the skin: under yaw the far cheek's
// silhouette moves toward the nose (the near one is the jawbone's edge, which stays; see the
// limits below). Each contour vertex of a 2.5D model with curves (Model::contour_curves;
// aam25d-build --contour-slide on) carries an ellipse in the horizontal section through it; at a
// pose the vertex is taken where that section's surface normal is perpendicular to the ray from
// the camera centre (its silhouette), shifted from the PDM's vertex by the curve's displacement
// between the base pose's silhouette and this one. The shift depends on the pose alone (the
// mean shape's curve), so the instance stays linear in the shape parameters; its derivative with
// respect to the pose increment enters the vertex Jacobians (common/warp_jacobian.h
// posedVertexJacobians).
//
// For the silhouette angle phi of a curve with centre c, semi-axes a (outward o) and d (forward
// f) and the camera centre C (head frame): with r = C - c, u = r.o / a, w = r.f / d, the
// tangency condition n(phi).(x(phi) - C) = 0 with n = (cos phi / a) o + (sin phi / d) f reads
// u cos phi + w sin phi = 1, so phi = atan2(w, u) - acos(1 / sqrt(u^2 + w^2)): the root on the
// camera's side of the face (the other is the far side of the head).
#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "common/model.h"
#include "common/shape.h"

namespace aam25d {

// The slide's limits (radians). Toward the nose, 80 degrees: beyond, the far cheek hides
// behind the nose. Toward the ear, none from the base angle: the cheek turned toward the
// camera keeps its points, because there the annotated jaw line is the jawbone's edge seen
// inside the face's outline, not the outline (IMM's turned views: the near side's jaw points
// lie on the jaw, and the cheek and ear reach past them to the silhouette).
inline constexpr double kContourMaxForwardAngle = 1.4;
inline constexpr double kContourMaxBackwardAngle = 0.0;

// silhouetteAngle's value for any scalar type (Ceres' Jets in the builder's landmark fit).
// `clamp` false: the angle without the limits.
template <typename T>
T silhouetteAngleOf(const ContourCurve& c, const T* camera, bool clamp = true) {
  using std::acos;
  using std::atan2;
  using std::sqrt;
  T u(0), w(0);
  for (int a = 0; a < 3; ++a) {
    const T r = camera[a] - T(c.centre[a]);
    u += r * T(c.outward[a] / c.lateral);
    w += r * T(c.forward[a] / c.depth);
  }
  const T rho2 = u * u + w * w;
  if (!(rho2 > T(1 + 1e-9))) return T(c.base_angle);  // inside the ellipse: no silhouette
  const T phi = atan2(w, u) - acos(T(1) / sqrt(rho2));
  if (!clamp) return phi;
  if (phi > T(kContourMaxForwardAngle)) return T(kContourMaxForwardAngle);
  if (phi < T(c.base_angle - kContourMaxBackwardAngle))
    return T(c.base_angle - kContourMaxBackwardAngle);
  return phi;
}

// The shift of the curve's vertex seen from `camera` (PDM frame): curvePoint at the silhouette
// angle minus curvePoint at the base angle.
template <typename T>
void contourShiftOf(const ContourCurve& c, const T* camera, T* shift) {
  using std::cos;
  using std::sin;
  const T phi = silhouetteAngleOf(c, camera);
  const T along = T(c.lateral) * (cos(phi) - T(std::cos(c.base_angle)));
  const T ahead = T(c.depth) * (sin(phi) - T(std::sin(c.base_angle)));
  for (int a = 0; a < 3; ++a) shift[a] = along * T(c.outward[a]) + ahead * T(c.forward[a]);
}

// `shape` (PDM frame) with its contour vertices shifted to their silhouettes seen through
// `pose` (PDM -> camera; the camera centre is pose^-1(0)).
Points3 slidShape(const std::vector<ContourCurve>& curves, Points3 shape,
                  const RigidTransform& pose);

// The point of the curve at angle phi (PDM frame).
Eigen::Vector3d curvePoint(const ContourCurve& curve, double phi);

// The silhouette angle of the curve seen from `camera_centre` (PDM frame), clamped to the
// limits; `d_angle`, where given, receives d phi / d camera_centre (zero when clamped or when
// the camera lies inside the ellipse, where there is no silhouette and phi is base_angle).
double silhouetteAngle(const ContourCurve& curve, const Eigen::Vector3d& camera_centre,
                       Eigen::RowVector3d* d_angle = nullptr);

// Per curve of the model at the accumulated pose `offset` (PDM -> PDM, the fitter's), the
// shift of its vertex in the PDM frame before the offset, and the shift's derivative with
// respect to the increment q = (w, t) applied on the left of the offset (fitter/internal/
// pose.h foldIncrement).
struct ContourShift {
  int vertex = -1;
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 6> d_shift_dq = Eigen::Matrix<double, 3, 6>::Zero();
};
std::vector<ContourShift> contourShifts(const Model& model, const RigidTransform& offset);
// The same for a camera centre given in the curves' frame, with its derivative with respect to
// whatever 6 parameters the caller increments (the shape start's camera-frame pose).
std::vector<ContourShift> contourShifts(const std::vector<ContourCurve>& curves,
                                        const Eigen::Vector3d& camera,
                                        const Eigen::Matrix<double, 3, 6>& d_camera);

// The model's camera centre in the PDM frame: base_pose^-1 (0).
Eigen::Vector3d cameraCentreInPdm(const Model& model);

// Sets c's centre and base angle (its axes and semi-axes given) so that `vertex` is the curve's
// silhouette seen from `camera` (PDM frame).
void placeCurve(const Eigen::Vector3d& vertex, const Eigen::Vector3d& camera, ContourCurve* c);

// The curves of a 2.5D model's contour landmarks (its scheme's, common/landmark_schemes.h),
// from its mean shape and base pose: the midline and the forward axis (the mean shape's
// thinnest principal axis, turned toward the base pose's camera), the lateral axis along the
// contour's ends, and per contour vertex the ellipse through it whose front reaches the depth
// of the face's midline at the vertex's height (the midline points' depth interpolated by
// height). `depth_scale` scales that depth. Vertices within a tenth of the face's half-width of
// the midline (the chin) get no curve: their silhouette does not move across the skin. Empty
// for a 2D model or a scheme without a contour.
std::vector<ContourCurve> contourCurvesOf(const Model& model, double depth_scale = 1.0);

}  // namespace aam25d
