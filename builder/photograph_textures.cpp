#include "builder/photograph_textures.h"

#include <functional>
#include <optional>

#include "common/contour_slide.h"
#include "common/error.h"
#include "common/image_file.h"
#include "common/pdm.h"
#include "common/progress.h"
#include "datasets/landmark_io.h"

namespace aam25d {
namespace {

// The PDM fitted to one photograph's landmarks; Error (naming the landmark file) when the fit is
// implausible.
PhotographFit fitOne(const Model& model, const std::string& image, const Landmarks2D& landmarks,
                     int width, int height, const PhotoFitOptions& options) {
  // The model's contour slides in the fit as in the fitter's (common/contour_slide.h).
  PhotoFitOptions sliding = options;
  sliding.fit.contour_curves = model.contour_curves;
  PhotoFit fit = fitPdmToPhotograph(model.pdm, width, height, landmarks, sliding);
  if (const std::optional<std::string> reason =
          implausiblePhotoFit(model.pdm, fit, landmarks, options))
    throw Error(landmarks.source, "implausible fit: " + *reason);
  return {image, landmarks, std::move(fit)};
}

// fit(i) for i < count in parallel, in order; the Errors go to the report, each naming its file.
std::vector<PhotographFit> fitEach(int count, const std::function<PhotographFit(int)>& fit,
                                   const char* progress_label, PhotographReport* report) {
  std::vector<std::optional<PhotographFit>> fitted(count);
  std::vector<std::string> why(count);
  ProgressLine progress(progress_label);
  int done = 0;
#pragma omp parallel for schedule(dynamic, 4)
  for (int i = 0; i < count; ++i) {
    try {
      fitted[i] = fit(i);
    } catch (const Error& e) {
      why[i] = e.what();
    }
#pragma omp critical
    progress.update(++done, count);
  }
  std::vector<PhotographFit> out;
  for (int i = 0; i < count; ++i) {
    if (fitted[i])
      out.push_back(std::move(*fitted[i]));
    else
      report->left_out.push_back(why[i] + "; left out");
  }
  return out;
}

}  // namespace

std::vector<PhotographFit> fitPhotographs(const Model& model,
                                          const std::vector<std::string>& images,
                                          const std::string& folders,
                                          const PhotoFitOptions& options,
                                          PhotographReport* report) {
  const int count = static_cast<int>(images.size());
  std::vector<PhotographFit> out = fitEach(
      count,
      [&](int i) {
        const std::string& path = images[i];
        const std::optional<std::string> file = findLandmarkFile(path);
        if (!file) throw Error(path, "no landmark file beside it");
        const Landmarks2D lm = readLandmarks(*file, model.landmark_count);
        const cv::Mat image = readImageFile(path, ImageMode::kGrey);
        return fitOne(model, path, lm, image.cols, image.rows, options);
      },
      "fitting the 3D PDM to the photographs' landmarks", report);
  report->listed += count;
  if (out.empty())
    throw Error(folders, count == 0
                             ? "--photos: no image in the folder"
                             : "--photos: none of the " + std::to_string(count) +
                                   " photographs could be used (" + report->left_out.front() + ")");
  return out;
}

std::vector<PhotographFit> refitPhotographs(const Model& model,
                                            const std::vector<PhotographFit>& fits,
                                            const PhotoFitOptions& options,
                                            PhotographReport* report) {
  return fitEach(
      static_cast<int>(fits.size()),
      [&](int i) {
        const Camera& c = fits[i].fit.camera;
        return fitOne(model, fits[i].image, fits[i].landmarks, c.width, c.height, options);
      },
      "fitting the photographs again with their shapes in the PDM", report);
}

std::vector<TextureSample> photographTextureSamples(const Model& model,
                                                    const std::vector<PhotographFit>& fits) {
  std::vector<TextureSample> samples;
  for (const PhotographFit& f : fits) {
    TextureSample s;
    s.image = f.image;
    s.vertices = projectPoints(
        f.fit.camera, f.fit.fit.pose,
        slidShape(model.contour_curves, shapeInstance(model.pdm, f.fit.fit.p), f.fit.fit.pose));
    s.view = kPhotographView;
    samples.push_back(std::move(s));
  }
  return samples;
}

}  // namespace aam25d
