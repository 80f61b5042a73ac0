#include "builder/monocular_textures.h"

#include "common/error.h"
#include "common/image_file.h"
#include "common/progress.h"
#include "common/warp.h"
#include "datasets/landmark_io.h"

namespace aam25d {

std::vector<MonocularFit> fitMonocularImages(const Model& model,
                                             const std::vector<std::string>& images,
                                             const PdmFitOptions& options,
                                             std::vector<std::string>* warnings) {
  std::vector<MonocularFit> fits;
  // The model's contour slides in these fits as in the fitter's, so that the meshes the
  // textures are sampled with follow the fitter's convention.
  PdmFitOptions sliding = options;
  sliding.contour_curves = model.contour_curves;
  ProgressLine progress("fitting the 3D PDM to monocular landmarks");
  for (size_t i = 0; i < images.size(); ++i) {
    progress.update(static_cast<int>(i), static_cast<int>(images.size()));
    const std::optional<std::string> file = findLandmarkFile(images[i]);
    if (!file) {
      if (warnings) warnings->push_back("'" + images[i] + "': no landmark file beside it; skipped");
      continue;
    }
    // Reading the header is enough to check the size against the model's camera.
    const cv::Mat image = readImageFile(images[i], ImageMode::kGreyHalf);
    const int w = model.camera.width, h = model.camera.height;
    if (std::abs(image.cols - (w + 1) / 2) > 1 || std::abs(image.rows - (h + 1) / 2) > 1)
      throw Error(images[i], "image size differs from the model camera's " + std::to_string(w) +
                                 "x" + std::to_string(h));
    const Landmarks2D lm = readLandmarks(*file, model.landmark_count);
    fits.push_back({images[i], *file, fitPdmToLandmarks(model.pdm, model.camera, lm, sliding)});
  }
  progress.update(static_cast<int>(images.size()), static_cast<int>(images.size()));
  return fits;
}

std::vector<TextureSample> monocularTextureSamples(const Model& model,
                                                   const std::vector<MonocularFit>& fits) {
  std::vector<TextureSample> samples;
  for (const MonocularFit& f : fits)
    samples.push_back({f.image, projectedMesh(model, f.fit.p, f.fit.pose)});
  return samples;
}

}  // namespace aam25d
