#include "builder/appearance_builder.h"

#include <memory>

#include "common/error.h"
#include "common/pdm.h"
#include "common/progress.h"
#include "common/texture_frame.h"

namespace aam25d {

AppearanceReport addAppearance(Model& model, std::vector<TextureSample> samples,
                               const AppearanceOptions& options) {
  if (samples.size() < 2) throw Error("an appearance model needs at least two training images");
  // The base mesh: s0 projected through the base pose, or a 2D model's own mean shape.
  std::vector<Eigen::Vector2d> s0p;
  if (model.is2d()) {
    const int v = model.pdm2d.vertexCount();
    for (int k = 0; k < v; ++k) s0p.emplace_back(model.pdm2d.s0[k], model.pdm2d.s0[v + k]);
  } else {
    s0p = projectPoints(model.camera, model.base_pose, shapeToPoints(model.pdm.s0));
  }
  model.base_mesh = layoutBaseMesh(s0p, model.triangles, options.mesh_width, options.target_pixels);
  const TextureFrame frame = textureFrameOf(model);
  WarpedTextureSource source(frame, std::move(samples));

  TexturePcaOptions pca = options.pca;
  std::unique_ptr<ProgressLine> line;
  std::string stage;
  pca.progress = [&](const std::string& s, int done, int total) {
    if (s != stage) {
      if (line) line->finish();
      stage = s;
      // The first pass over the textures is where the images are warped.
      line = std::make_unique<ProgressLine>(s == "texture mean" ? "warping training textures" : s);
    }
    line->update(done, total);
  };
  model.appearance = textureModel(source, pca);
  if (line) line->finish();
  return {source.count(), source.outsideSamples()};
}

}  // namespace aam25d
