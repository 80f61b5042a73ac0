#pragma once
// The weighting step of the robust algorithms (section 3.4): per pixel, the visibility of the
// current mesh (back-face culling, figure 5, and optionally a depth test) times the Talwar
// weight of its error (eq. 32), the threshold sigma from a fixed outlier fraction or from the
// model's per-sample MAD scales. A feature image's channels share their pixel's visibility.
#include <Eigen/Core>

#include "fitter/internal/fit_model.h"
#include "fitter/internal/robust_weights.h"
#include "fitter/internal/warp_evaluation.h"
#include "fitter/types.h"

namespace aam25d {

class RobustWeighting {
 public:
  RobustWeighting(const FitModel& fm, const Params& params) : fm_(fm), params_(params) {}
  // rho(E) over the samples (pixels x channels) of the mesh `ev` describes.
  RobustWeights operator()(const WarpEvaluation& ev, const Eigen::VectorXf& error) const;

 private:
  std::vector<char> pixelVisibility(const WarpEvaluation& ev) const;
  const FitModel& fm_;
  Params params_;
};

// RMS of an error image, weighted (weights null: all one); zero when nothing is weighted.
double weightedRms(const Eigen::VectorXf& error, const Eigen::VectorXf* weights, int threads = 1);

}  // namespace aam25d
