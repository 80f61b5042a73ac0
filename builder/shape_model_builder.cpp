#include "builder/shape_model_builder.h"

#include <chrono>
#include <ctime>

#include "builder/base_mesh.h"
#include "builder/base_pose.h"
#include "common/contour_slide.h"
#include "common/pdm.h"
#include "common/version.h"

namespace aam25d {

std::string utcTimestamp() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

ShapeModelBuild buildShapeModel(const std::vector<Points3>& shapes, const Camera& camera,
                                const std::string& landmark_scheme, const ShapePcaOptions& options,
                                bool contour_slide) {
  ShapeModelBuild build;
  build.gpa = generalisedProcrustes(shapes);
  const PdmFrame frame = estimatePdmFrame(build.gpa);
  for (size_t i = 0; i < shapes.size(); ++i) {
    build.aligned.push_back(frame.from_gpa * build.gpa.aligned[i]);
    build.training_poses.push_back(
        {build.gpa.poses[i].R * frame.from_gpa.transpose(), build.gpa.poses[i].t});
  }
  const ShapePcaResult pca = shapePca(build.aligned, options);
  build.total_variance = pca.total_variance;

  Model& m = build.model;
  m.tool_version = kToolVersion;
  m.created = utcTimestamp();
  m.landmark_scheme = landmark_scheme;
  m.landmark_count = static_cast<int>(shapes[0].cols());
  m.training_shapes = static_cast<int>(shapes.size());
  m.shape_variance_kept = pca.variance_kept;
  m.camera = camera;
  m.base_pose = frame.base_pose;
  m.pdm = pca.model;
  m.triangles = delaunayTriangles(projectPoints(camera, m.base_pose, shapeToPoints(m.pdm.s0)));
  if (contour_slide) m.contour_curves = contourCurvesOf(m);
  return build;
}

}  // namespace aam25d
