#pragma once
// Build-time statistics that need the fitter: fits of the training images give the robust
// fitters' per-pixel scale (paper section 3.4.1: "the scale estimation can be moved into the AAM
// model building process by ... fitting every (unoccluded) training image and then estimate the
// MAD fitting error"), and the face detectors' box relations (builder/box_relations.h).
#include <map>
#include <string>
#include <vector>

#include "builder/training_textures.h"
#include "common/model.h"

namespace aam25d {

struct TrainingFitOptions {
  int max_fits = 120;       // training images fitted (evenly spread over the samples)
  int max_iterations = 20;  // ESFA iterations per fit
  // Talwar threshold = constant * 1.4826 * median |E(x)| (the MAD scale of a zero-median
  // residual); 2.795 is the Talwar constant for 95 % Gaussian efficiency.
  double talwar_constant = 2.795;
  double min_sigma = 2.0;  // grey levels: a floor against pixels the model reproduces exactly
  int max_detections = 60;
};

struct TrainingFitReport {
  int fits = 0;
  double median_rms = 0;                  // grey levels, of the training fits' error images
  double median_sigma = 0;                // grey levels, over pixels
  std::map<std::string, int> detections;  // per detector, training images where it found the face
};

// Per pixel, the Talwar threshold from the training fits' residuals |E(x)| (residuals[x]: one per
// fit): talwar_constant * 1.4826 * median, the median of an even count being the mean of the two
// middle values (common/statistics.h), and at least min_sigma.
Eigen::VectorXd talwarThresholds(const std::vector<std::vector<float>>& residuals,
                                 const TrainingFitOptions& options = {});

// Fits the samples taken by the model's camera (view 0) with ESFA, starting from their own
// vertices, and sets model.appearance.robust_scale and each coarse level's (the residuals of the
// same fits in that level's frame); then addDetectorBoxRelations. Shows progress on a terminal.
TrainingFitReport addTrainingFitStatistics(Model& model, const std::vector<TextureSample>& samples,
                                           const TrainingFitOptions& options = {});

}  // namespace aam25d
