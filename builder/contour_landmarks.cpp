#include "builder/contour_landmarks.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include "common/landmark_schemes.h"

namespace aam25d {

std::vector<bool> contourLandmarks(const std::string& scheme, int count) {
  std::vector<bool> contour(count, false);
  if (const LandmarkScheme* s = findLandmarkScheme(scheme, static_cast<size_t>(count)))
    for (int i : s->contour) contour[i] = true;
  return contour;
}

int mostFrontalCamera(const Rig& rig, const Points3& fixed_points,
                      const std::vector<bool>& present) {
  const Eigen::Vector3d centre = fixed_points.rowwise().mean();
  const Points3 centred = fixed_points.colwise() - centre;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(centred * centred.transpose());
  Eigen::Vector3d normal = eig.eigenvectors().col(0);
  // Orient the normal toward the cameras (their mean centre).
  Eigen::Vector3d rig_centre = Eigen::Vector3d::Zero();
  int n = 0;
  for (size_t c = 0; c < rig.size(); ++c)
    if (present[c]) {
      rig_centre += rig.poses[c].inverse().t;
      ++n;
    }
  rig_centre /= std::max(n, 1);
  if (normal.dot(rig_centre - centre) < 0) normal = -normal;

  int best = -1;
  double best_cos = -2;
  for (size_t c = 0; c < rig.size(); ++c) {
    if (!present[c]) continue;
    const Eigen::Vector3d to_camera = (rig.poses[c].inverse().t - centre).normalized();
    const double cosine = normal.dot(to_camera);
    if (cosine > best_cos) {
      best_cos = cosine;
      best = static_cast<int>(c);
    }
  }
  return best;
}

ContourTriangulation triangulateContourLandmark(
    const Rig& rig, const std::vector<std::optional<Eigen::Vector2d>>& observations,
    const TriangulatedPoint& all_views, int reference, double slide_px,
    const TriangulationOptions& options) {
  ContourTriangulation out;
  out.used.assign(rig.size(), false);
  // A view agrees with the reference when the two triangulate together within slide_px.
  TriangulationOptions pair_options = options;
  pair_options.robust_scale_px = 0;
  std::vector<std::optional<Eigen::Vector2d>> kept(rig.size());
  kept[reference] = observations[reference];
  out.used[reference] = true;
  int kept_views = 1;
  for (size_t c = 0; c < rig.size(); ++c) {
    if (!observations[c] || static_cast<int>(c) == reference) continue;
    std::vector<std::optional<Eigen::Vector2d>> pair(rig.size());
    pair[reference] = observations[reference];
    pair[c] = observations[c];
    const TriangulatedPoint p = triangulatePoint(rig, pair, pair_options);
    if (p.view_errors_px[reference] <= slide_px && p.view_errors_px[c] <= slide_px) {
      kept[c] = observations[c];
      out.used[c] = true;
      ++kept_views;
    } else {
      ++out.slid;
    }
  }
  if (out.slid == 0) {
    out.point = all_views;
    return out;
  }
  if (kept_views >= 2) {
    out.point = triangulatePoint(rig, kept, options);
  } else {
    // Re-derive the depth: on the reference ray, at the all-view point's depth in that camera.
    const Camera& cam = rig.cameras[reference];
    const RigidTransform& pose = rig.poses[reference];
    const Eigen::Vector2d xn = pixelToNormalized(cam, *observations[reference]);
    const double depth = pose.apply(all_views.X).z();
    const Eigen::Vector3d Xc = depth * Eigen::Vector3d(xn.x(), xn.y(), 1.0);
    out.point.X = pose.inverse().apply(Xc);
    out.point.views = 1;
    out.point.rms_px = reprojectionError(rig, reference, out.point.X, *observations[reference]);
  }
  out.point.view_errors_px.assign(rig.size(), std::numeric_limits<double>::quiet_NaN());
  for (size_t c = 0; c < rig.size(); ++c)
    if (observations[c])
      out.point.view_errors_px[c] =
          reprojectionError(rig, static_cast<int>(c), out.point.X, *observations[c]);
  return out;
}

}  // namespace aam25d
