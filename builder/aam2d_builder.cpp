#include "builder/aam2d_builder.h"

#include "builder/base_mesh.h"
#include "builder/box_relations.h"
#include "builder/shape_model_2d.h"
#include "builder/shape_model_builder.h"
#include "builder/training_fits.h"
#include "common/error.h"
#include "common/image_file.h"
#include "common/version.h"
#include "datasets/image_folder.h"
#include "datasets/landmark_io.h"

namespace aam25d {

Model build2dModel(const std::vector<std::string>& dirs, const Aam2dOptions& options,
                   Aam2dReport* report) {
  Aam2dReport local;
  Aam2dReport& rep = report ? *report : local;
  std::vector<TextureSample> samples;
  std::vector<std::vector<Eigen::Vector2d>> shapes;
  std::string scheme;
  cv::Size first_size;
  for (const std::string& dir : dirs) {
    for (const std::string& image : listImages(dir)) {
      const std::optional<std::string> file = findLandmarkFile(image);
      if (!file) {
        rep.warnings.push_back("'" + image + "': no landmark file beside it; skipped");
        continue;
      }
      const int expected = shapes.empty() ? -1 : static_cast<int>(shapes[0].size());
      const Landmarks2D lm = readLandmarks(*file, expected);
      if (first_size.empty()) {
        const cv::Mat im = readImageFile(image, ImageMode::kGrey);
        first_size = im.size();
        scheme = lm.scheme;
      }
      shapes.push_back(lm.points);
      samples.push_back({image, lm.points, 0});
    }
  }
  if (shapes.size() < static_cast<size_t>(std::max(2, options.min_images)))
    throw Error(options.min_images_why + " needs at least " +
                std::to_string(std::max(2, options.min_images)) + " annotated images (found " +
                std::to_string(shapes.size()) + ")");
  rep.images = static_cast<int>(shapes.size());
  rep.shapes = shapes;

  const ShapeModel2dResult shape = buildShapeModel2d(shapes, options.pca);
  Model m;
  m.tool_version = kToolVersion;
  m.created = utcTimestamp();
  m.landmark_scheme = scheme;
  m.landmark_count = shape.pdm.vertexCount();
  m.training_shapes = rep.images;
  m.shape_variance_kept = shape.variance_kept;
  m.pdm2d = shape.pdm;
  // A 2D model has no camera; the file records the training image size and a nominal pinhole.
  m.camera.width = first_size.width;
  m.camera.height = first_size.height;
  m.camera.K << first_size.width, 0, 0.5 * (first_size.width - 1), 0, first_size.width,
      0.5 * (first_size.height - 1), 0, 0, 1;
  std::vector<Eigen::Vector2d> s0;
  const int v = m.landmark_count;
  for (int k = 0; k < v; ++k) s0.emplace_back(m.pdm2d.s0[k], m.pdm2d.s0[v + k]);
  m.triangles = delaunayTriangles(s0);
  rep.texture = addAppearance(m, samples, options.appearance);
  rep.detections = addDetectorBoxRelations(m, samples);
  return m;
}

}  // namespace aam25d
