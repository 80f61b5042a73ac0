#include "builder/stereo_shapes.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "builder/contour_landmarks.h"
#include "common/error.h"
#include "common/image_file.h"
#include "common/landmarks.h"
#include "common/statistics.h"
#include "datasets/image_folder.h"
#include "datasets/landmark_io.h"

namespace aam25d {

namespace fs = std::filesystem;

double reprojectionRms(const std::vector<TriangulatedFrame>& frames,
                       const std::vector<bool>& select) {
  double sum2 = 0;
  long n = 0;
  for (const TriangulatedFrame& f : frames)
    for (size_t i = 0; i < f.point_rms_px.size(); ++i)
      if (i < select.size() && select[i]) {
        sum2 += f.point_rms_px[i] * f.point_rms_px[i] * f.point_views[i];
        n += f.point_views[i];
      }
  return n ? std::sqrt(sum2 / n) : 0.0;
}

double allObservationsRms(const std::vector<TriangulatedFrame>& frames,
                          const std::vector<bool>& select) {
  double sum2 = 0;
  long n = 0;
  for (const TriangulatedFrame& f : frames)
    for (size_t i = 0; i < f.view_errors_px.size(); ++i)
      if (i < select.size() && select[i])
        for (double e : f.view_errors_px[i])
          if (std::isfinite(e)) {
            sum2 += e * e;
            ++n;
          }
  return n ? std::sqrt(sum2 / n) : 0.0;
}

namespace {

TriangulatedFrame triangulateFrame(const Rig& rig, const std::vector<Landmarks2D>& views,
                                   const std::vector<bool>& present, const std::string& name,
                                   const std::vector<bool>& contour,
                                   const StereoShapeOptions& options) {
  const size_t count = [&] {
    for (size_t c = 0; c < views.size(); ++c)
      if (present[c]) return views[c].size();
    return size_t(0);
  }();
  TriangulatedFrame frame;
  frame.name = name;
  frame.points.resize(3, count);
  frame.point_rms_px.resize(count);
  frame.point_views.resize(count);
  frame.view_errors_px.resize(count);
  for (size_t c = 0; c < views.size(); ++c) frame.views += present[c];

  std::vector<std::vector<std::optional<Eigen::Vector2d>>> obs(count);
  std::vector<TriangulatedPoint> points(count);
  for (size_t i = 0; i < count; ++i) {
    obs[i].resize(rig.size());
    for (size_t c = 0; c < views.size(); ++c)
      if (present[c]) obs[i][c] = views[c].points[i];
    points[i] = triangulatePoint(rig, obs[i], options.triangulation);
  }

  // Contour landmarks: see builder/contour_landmarks.h. The slide threshold follows the frame's
  // own accuracy on the fixed landmarks.
  std::vector<int> fixed;
  double fixed_sum2 = 0;
  long fixed_n = 0;
  for (size_t i = 0; i < count; ++i)
    if (i >= contour.size() || !contour[i]) {
      fixed.push_back(static_cast<int>(i));
      fixed_sum2 += points[i].rms_px * points[i].rms_px * points[i].views;
      fixed_n += points[i].views;
    }
  const bool has_contour =
      std::count(contour.begin(), contour.end(), true) > 0 && fixed.size() >= 3;
  int reference = -1;
  double slide_px = 0;
  if (has_contour) {
    Points3 fixed_points(3, fixed.size());
    for (size_t k = 0; k < fixed.size(); ++k) fixed_points.col(k) = points[fixed[k]].X;
    reference = mostFrontalCamera(rig, fixed_points, present);
    slide_px =
        std::max(options.contour_slide_floor_px,
                 options.contour_slide_factor * std::sqrt(fixed_sum2 / std::max(fixed_n, 1L)));
  }
  frame.reference_camera = reference;

  double sum2 = 0;
  long n = 0;
  for (size_t i = 0; i < count; ++i) {
    TriangulatedPoint p = points[i];
    if (has_contour && i < contour.size() && contour[i]) {
      const ContourTriangulation ct = triangulateContourLandmark(rig, obs[i], points[i], reference,
                                                                 slide_px, options.triangulation);
      p = ct.point;
      frame.slid_observations += ct.slid;
    }
    frame.points.col(i) = p.X;
    frame.point_rms_px[i] = p.rms_px;
    frame.point_views[i] = p.views;
    frame.view_errors_px[i] = p.view_errors_px;
    sum2 += p.rms_px * p.rms_px * p.views;
    n += p.views;
  }
  frame.rms_px = std::sqrt(sum2 / std::max<long>(n, 1));
  return frame;
}

}  // namespace

StereoShapeReport triangulateSessions(const Rig& rig,
                                      const std::vector<std::vector<std::string>>& sessions,
                                      const StereoShapeOptions& options) {
  StereoShapeReport report;
  report.landmark_count = options.expected_landmarks;
  std::vector<TriangulatedFrame> frames;
  for (const std::vector<std::string>& dirs : sessions) {
    if (dirs.size() != rig.size())
      throw Error(dirs.empty() ? std::string("--stereo") : dirs[0],
                  "this session has " + std::to_string(dirs.size()) +
                      " folders but the calibration has " + std::to_string(rig.size()) +
                      " cameras");
    const std::vector<FrameGroup> groups =
        pairFrames(dirs, options.allow_partial_frames, &report.warnings);
    for (const FrameGroup& g : groups) {
      std::vector<Landmarks2D> views(rig.size());
      std::vector<bool> present(rig.size(), false);
      std::string name;
      for (size_t c = 0; c < rig.size(); ++c) {
        if (g.images[c].empty()) continue;
        if (name.empty()) name = g.images[c];
        const std::optional<std::string> file = findLandmarkFile(g.images[c]);
        if (!file) {
          report.warnings.push_back("'" + g.images[c] +
                                    "': no landmark file beside it; view skipped");
          continue;
        }
        // The images themselves carry the textures later; a missing or corrupt one is an error
        // now rather than a surprise at the texture step.
        readImageFile(g.images[c], ImageMode::kGreyQuarter);
        views[c] = readLandmarks(*file, report.landmark_count);
        if (report.landmark_count < 0) report.landmark_count = static_cast<int>(views[c].size());
        if (report.scheme.empty())
          report.scheme =
              views[c].scheme.empty() ? schemeForCount(views[c].size()) : views[c].scheme;
        present[c] = true;
      }
      if (std::count(present.begin(), present.end(), true) < 2) {
        report.warnings.push_back("frame '" + name + "': fewer than two annotated views; skipped");
        continue;
      }
      frames.push_back(triangulateFrame(rig, views, present, name,
                                        contourLandmarks(report.scheme, report.landmark_count),
                                        options));
      for (size_t c = 0; c < rig.size(); ++c)
        frames.back().images.push_back(present[c] ? g.images[c] : std::string());
    }
  }
  if (frames.empty())
    throw Error(
        "no frame could be triangulated: every frame needs landmark files in at least two cameras");

  std::vector<double> rms;
  for (const TriangulatedFrame& f : frames) rms.push_back(f.rms_px);
  const double limit = std::max(options.outlier_factor * median(rms), options.outlier_floor_px);
  for (TriangulatedFrame& f : frames) {
    if (f.rms_px > limit) {
      char buf[160];
      std::snprintf(
          buf, sizeof buf,
          "': reprojection RMS %.2f px is far above the rest (limit %.2f px); frame dropped",
          f.rms_px, limit);
      report.warnings.push_back("frame '" + f.name + buf);
      report.dropped.push_back(std::move(f));
    } else {
      report.kept.push_back(std::move(f));
    }
  }
  return report;
}

StereoStatistics stereoStatistics(const StereoShapeReport& tri) {
  StereoStatistics st;
  const std::vector<bool> all(tri.landmark_count, true);
  const std::vector<bool> contour = contourLandmarks(tri.scheme, tri.landmark_count);
  std::vector<bool> inner(contour.size());
  for (size_t i = 0; i < contour.size(); ++i) inner[i] = !contour[i];
  st.rms_all_px = reprojectionRms(tri.kept, all);
  st.rms_inner_px = reprojectionRms(tri.kept, inner);
  st.rms_contour_px = reprojectionRms(tri.kept, contour);
  st.rms_all_observations_px = allObservationsRms(tri.kept, all);
  st.rms_contour_all_observations_px = allObservationsRms(tri.kept, contour);
  for (const TriangulatedFrame& f : tri.kept) {
    st.slid_observations += f.slid_observations;
    for (const auto& errors : f.view_errors_px)
      for (double e : errors) st.observations += std::isfinite(e);
  }
  st.landmark_rms_px.resize(tri.landmark_count);
  for (int i = 0; i < tri.landmark_count; ++i) {
    std::vector<bool> one(tri.landmark_count, false);
    one[i] = true;
    st.landmark_rms_px[i] = reprojectionRms(tri.kept, one);
  }
  st.worst_landmarks.resize(tri.landmark_count);
  for (int i = 0; i < tri.landmark_count; ++i) st.worst_landmarks[i] = i;
  std::sort(st.worst_landmarks.begin(), st.worst_landmarks.end(),
            [&](int a, int b) { return st.landmark_rms_px[a] > st.landmark_rms_px[b]; });
  return st;
}

}  // namespace aam25d
