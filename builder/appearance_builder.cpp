#include "builder/appearance_builder.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "common/error.h"
#include "common/model_levels.h"
#include "common/pdm.h"
#include "common/progress.h"
#include "common/texture_frame.h"

namespace aam25d {

namespace {

// The texture PCA of `samples` in `frame`, with the progress shown under `label`.
AppearanceModel warpedTextureModel(const TextureFrameSpec& frame,
                                   const std::vector<TextureSample>& samples, double image_blur,
                                   FeatureType features, const AppearanceOptions& options,
                                   const TexturePcaOptions& pca_options, const std::string& label,
                                   AppearanceReport* report) {
  TexturePcaOptions pca = pca_options;
  std::unique_ptr<ProgressLine> line;
  std::string stage;
  pca.progress = [&](const std::string& s, int done, int total) {
    if (s != stage) {
      if (line) line->finish();
      stage = s;
      // The first pass over the textures is where the images are warped.
      line = std::make_unique<ProgressLine>(
          label + (s == "texture mean" ? "warping training textures" : s));
    }
    line->update(done, total);
  };
  const WarpedTextureBlocksFactory& make =
      options.texture_blocks ? options.texture_blocks : localWarpedTextureBlocks;
  const std::unique_ptr<WarpedTextureBlocks> blocks =
      make(frame, samples, image_blur, features, pca.block_size, pca.progress);
  TexturePcaReport pca_report;
  AppearanceModel appearance = textureModel(*blocks, pca, &pca_report);
  if (line) line->finish();
  if (pca_report.method == TexturePcaMethod::kRandomized)
    std::printf(
        "%srandomised texture PCA (sketch %d, %.0f reads of each texture): %d modes explain "
        "%.2f %% of the variance; the exact PCA's %d at most %.2f %%\n",
        label.c_str(), pca_report.sketch_width, pca_report.passes, appearance.modeCount(),
        100 * appearance.variance_kept, appearance.modeCount(),
        100 * std::min(1.0, appearance.variance_kept + pca_report.unexplained_bound));
  if (report) *report = {blocks->count(), blocks->outsideSamples()};
  return appearance;
}

// The fewest leading modes whose variances reach `fraction` of all the modes' variance.
int modesKeeping(const Eigen::VectorXd& variances, double fraction) {
  const double total = variances.sum();
  double kept = 0;
  for (int k = 0; k < variances.size(); ++k) {
    kept += variances[k];
    if (kept >= fraction * total * (1 - 1e-12)) return k + 1;
  }
  return static_cast<int>(variances.size());
}

}  // namespace

int defaultTargetPixels(FeatureType features) {
  return features == FeatureType::kDsift ? 6000 : 25000;
}

std::vector<CoarseLevelOptions> coarseLevelsOf(const std::vector<int>& pixels) {
  std::vector<CoarseLevelOptions> levels;
  const double L = static_cast<double>(pixels.size());
  for (size_t i = 0; i < pixels.size(); ++i) levels.push_back({pixels[i], 1 - 0.2 * (L - i) / L});
  return levels;
}

AppearanceReport addAppearance(Model& model, std::vector<TextureSample> samples,
                               const AppearanceOptions& options) {
  if (samples.size() < 2) throw Error("an appearance model needs at least two training images");
  for (const CoarseLevelOptions& l : options.coarse_levels)
    if (l.target_pixels < 1 || !(l.shape_variance > 0 && l.shape_variance <= 1))
      throw Error("a coarse level needs a positive pixel count and a shape variance in (0, 1]");
  // The base mesh: s0 projected through the base pose, or a 2D model's own mean shape.
  std::vector<Eigen::Vector2d> s0p;
  if (model.is2d()) {
    const int v = model.pdm2d.vertexCount();
    for (int k = 0; k < v; ++k) s0p.emplace_back(model.pdm2d.s0[k], model.pdm2d.s0[v + k]);
  } else {
    s0p = projectPoints(model.camera, model.base_pose, shapeToPoints(model.pdm.s0));
  }
  model.base_mesh = layoutBaseMesh(
      s0p, model.triangles, options.mesh_width,
      options.target_pixels > 0 ? options.target_pixels : defaultTargetPixels(options.features),
      options.band);
  AppearanceReport report;
  model.features = options.features;
  const BaseMeshGeometry& fine = model.base_mesh;
  model.appearance =
      warpedTextureModel({fine.vertices, model.triangles, fine.width, fine.height, fine.band},
                         samples, 0, options.features, options, options.pca, "", &report);

  // Coarse levels, finest first so that each can be compared with the one above it.
  model.coarse_levels.clear();
  const Eigen::VectorXd& shape_variances =
      model.is2d() ? model.pdm2d.variances : model.pdm.variances;
  size_t finer_pixels = model.base_mesh.pixels.size();
  for (size_t i = options.coarse_levels.size(); i-- > 0;) {
    const CoarseLevelOptions& o = options.coarse_levels[i];
    CoarseLevel level;
    level.base_mesh = layoutBaseMesh(s0p, model.triangles, 0, o.target_pixels, options.band);
    if (level.base_mesh.pixels.size() > 0.7 * finer_pixels) continue;
    finer_pixels = level.base_mesh.pixels.size();
    level.image_blur = levelImageBlur(level.base_mesh.scale);
    level.shape_modes = modesKeeping(shape_variances, o.shape_variance);
    TexturePcaOptions pca = options.pca;
    // No more appearance modes than the finest level: a coarse level explains less detail.
    pca.max_modes = pca.max_modes < 0 ? model.appearance.modeCount()
                                      : std::min(pca.max_modes, model.appearance.modeCount());
    const BaseMeshGeometry& g = level.base_mesh;
    level.appearance =
        warpedTextureModel({g.vertices, model.triangles, g.width, g.height, g.band}, samples,
                           level.image_blur, options.features, options, pca,
                           "level " + std::to_string(i + 1) + " of " +
                               std::to_string(options.coarse_levels.size() + 1) + ": ",
                           nullptr);
    model.coarse_levels.insert(model.coarse_levels.begin(), std::move(level));
  }
  return report;
}

}  // namespace aam25d
