#pragma once
// The MAP fit: Gaussian priors on the shape parameters p (the PDM's mode variances) and on the
// appearance parameters lambda (the appearance modes' variances), weighed against the noise
// variance sigma^2 of the residual outside the appearance modes, as in the probabilistic AAM
// (Alabort-i-Medina and Zafeiriou, "Bayesian Active Appearance Models", CVPR 2014; "A Unified
// Framework for Compositional Fitting of Active Appearance Models", IJCV 2017). Multiplied by
// 2 sigma^2, the negative log posterior is
//   ||E||^2 + w sigma^2 (sum_i p_i^2 / var_p_i + sum_j lambda_j^2 / var_lambda_j),
// with w = 1 for independent pixels. Neighbouring pixels are not independent, so the data
// term counts fewer samples than pixels: w is the pixel count over that effective sample
// size, chosen at build time (Model::prior_weight). Pose, similarity, gain and offset have flat
// priors. w = 0 is the maximum-likelihood fit of the paper, bit for bit.
#include <Eigen/Core>
#include <cmath>

#include "common/model.h"
#include "fitter/internal/fit_model.h"
#include "fitter/types.h"

namespace aam25d {

// The weight for a model that stores none (2D models, format 1.3 and older). Measured on IMM,
// 5 folds of 6 unseen persons, detector start, 40 iterations: within 7.5 px ESFA 57.8 % at
// w = 0, 73.3 % at 1000 (68.3 at 300, 72.8 at 3000); SIC 2D 52.8 % at 0, 76.7 % at 1000.
// aam25d-build's own leave-persons-out choice for persons 01-24 was 1000 as well.
inline constexpr double kFallbackPriorWeight = 1000.0;

// sigma^2: the training textures' mean squared residual per pixel outside the appearance
// modes, from the PCA's kept fraction (grey levels^2); 0 for a model without appearance.
double residualVariance(const Model& model);

// The weight a fit uses: Params::prior_weight, else the model's, else the fallback.
double priorWeight(const Model& model, const Params& params);

class ParameterPrior {
 public:
  ParameterPrior() = default;  // inactive
  ParameterPrior(const Model& model, double weight);
  // The prior of a fit model's own parameters: with per-sample noise its lambda and its
  // residual variance are the whitened ones (FitModel::appearanceVariances,
  // FitModel::noiseVarianceFactor).
  ParameterPrior(const FitModel& fm, double weight);

  bool active() const { return active_; }
  // w sigma^2: what the prior terms (and the landmark anchors, fitter/internal/landmark_anchors.h) are
  // weighed by against ||E||^2; 0 when inactive.
  double scale() const { return scale_; }
  // Per parameter, w sigma^2 / variance: n entries for p, m + 2 for lambda (0 for the gain and
  // offset).
  const Eigen::VectorXd& shapePrecision() const { return shape_; }
  const Eigen::VectorXd& appearancePrecision() const { return appearance_; }

  // Adds the prior of the parameters x, whose increment d occupies rows [first, first + x.size())
  // of the normal equations H d = b, to them. `additive`: the update is x + d (the 2.5D
  // algorithms, lambda everywhere); otherwise it is x - d to first order (the inverse
  // compositional 2D warps).
  static void add(const Eigen::VectorXd& precision, const Eigen::VectorXd& x, int first,
                  bool additive, Eigen::MatrixXd* H, Eigen::VectorXd* b);

  // The MAP lambda when it is solved alone from its least-squares estimate c with a Gram
  // matrix of identity: c_j / (1 + precision_j).
  Eigen::VectorXd shrinkAppearance(const Eigen::VectorXd& c) const;

 private:
  void set(const Model& model, double weight, double noise_factor,
           const Eigen::VectorXd& appearance_variances);
  bool active_ = false;
  double scale_ = 0;
  Eigen::VectorXd shape_, appearance_;
};

}  // namespace aam25d
