#include "builder/training_fits.h"

#include <algorithm>

#include "builder/box_relations.h"
#include "common/error.h"
#include "common/image_file.h"
#include "common/model_levels.h"
#include "common/progress.h"
#include "common/statistics.h"
#include "common/warp.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"
#include "fitter/internal/fitter_internals.h"

namespace aam25d {

Eigen::VectorXd talwarThresholds(const std::vector<std::vector<float>>& residuals,
                                 const TrainingFitOptions& options) {
  Eigen::VectorXd sigma(static_cast<Eigen::Index>(residuals.size()));
  for (size_t x = 0; x < residuals.size(); ++x) {
    const std::vector<float>& v = residuals[x];
    sigma[x] = std::max(options.min_sigma, options.talwar_constant * 1.4826 *
                                               median(std::vector<double>(v.begin(), v.end())));
  }
  return sigma;
}

TrainingFitReport addTrainingFitStatistics(Model& model, const std::vector<TextureSample>& samples,
                                           const TrainingFitOptions& options) {
  TrainingFitReport report;
  const std::vector<int> own_camera = ownCameraSamples(samples);
  if (own_camera.empty()) return report;

  // Robust scale from training fits.
  Params params;
  params.algorithm = Algorithm::kEsfa;
  params.max_iterations = options.max_iterations;
  params.coarse_to_fine = false;  // from the true landmarks: the finest level alone
  const auto fit_model = std::make_shared<const FitModel>(model, PixelNoise::kUniform);
  const Fitter fitter = FitterInternals::sharing(fit_model, params);
  const std::vector<int> picked = evenlySpread(own_camera, options.max_fits);
  const int N = fit_model->sampleCount();
  std::vector<std::vector<float>> residuals(N);
  // The coarse levels' residuals at the same fitted landmarks, each in its own frame of the
  // image smoothed for it, with lambda projected (the normalisation algorithms' estimate).
  const std::vector<std::shared_ptr<const FitModel>>& coarse = fit_model->coarseLevels();
  std::vector<std::vector<std::vector<float>>> coarse_residuals(coarse.size());
  for (size_t l = 0; l < coarse.size(); ++l) coarse_residuals[l].resize(coarse[l]->sampleCount());
  std::vector<double> rms;
  ProgressLine progress("training fits");
  for (size_t j = 0; j < picked.size(); ++j) {
    progress.update(static_cast<int>(j), static_cast<int>(picked.size()));
    const int i = picked[j];
    const TextureSample& s = samples[i];
    const cv::Mat image = readImageFile(s.image, ImageMode::kGrey);
    if (image.cols != model.camera.width || image.rows != model.camera.height) continue;
    const FitResult r = fitter.fit(image, initialEstimateFromLandmarks(model, s.vertices));
    if (r.status == FitStatus::kDiverged) continue;
    // The error image at the fitted parameters.
    const cv::Mat grey = toGreyFloat(image);
    const Eigen::VectorXf warped =
        warpToFrame(fit_model->featuresOf(grey), fit_model->frame(), r.landmarks);
    Eigen::VectorXf appearance = fit_model->mean();
    appearance.noalias() += fit_model->basis() * r.lambda.cast<float>();
    const Eigen::VectorXf E = appearance - warped;
    for (int x = 0; x < N; ++x) residuals[x].push_back(std::abs(E[x]));
    for (size_t l = 0; l < coarse.size(); ++l) {
      const FitModel& level = *coarse[l];
      const Eigen::VectorXf w = warpToFrame(level.featuresOf(levelImage(grey, level.imageBlur())),
                                            level.frame(), r.landmarks);
      const Eigen::VectorXf centred = w - level.mean();
      const Eigen::VectorXf El = level.basis() * (level.basis().transpose() * centred) - centred;
      for (int x = 0; x < level.sampleCount(); ++x)
        coarse_residuals[l][x].push_back(std::abs(El[x]));
    }
    rms.push_back(r.error);
  }
  progress.finish();
  report.fits = static_cast<int>(rms.size());
  if (report.fits >= 3) {
    model.appearance.robust_scale = talwarThresholds(residuals, options);
    for (size_t l = 0; l < coarse.size(); ++l)
      model.coarse_levels[l].appearance.robust_scale =
          talwarThresholds(coarse_residuals[l], options);
    const Eigen::VectorXd& sigma = model.appearance.robust_scale;
    report.median_rms = median(rms);
    report.median_sigma = median(std::vector<double>(sigma.data(), sigma.data() + sigma.size()));
  }

  report.detections = addDetectorBoxRelations(model, samples, options.max_detections);
  return report;
}

}  // namespace aam25d
