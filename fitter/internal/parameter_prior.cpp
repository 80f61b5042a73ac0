#include "fitter/internal/parameter_prior.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"

namespace aam25d {
namespace {

// w sigma^2 / variance, 0 where a mode has no variance to speak of (a flat prior there rather
// than an infinite one).
Eigen::VectorXd precisions(const Eigen::VectorXd& variances, double scale) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(variances.size());
  for (Eigen::Index i = 0; i < variances.size(); ++i)
    if (variances[i] > 0) out[i] = scale / variances[i];
  return out;
}

}  // namespace

double residualVariance(const Model& model) {
  const AppearanceModel& a = model.appearance;
  if (a.empty() || !(a.variance_kept > 0)) return 0.0;
  // variances are the kept eigenvalues of the texture covariance; their sum over the kept
  // fraction is the total, the rest lies outside the modes.
  const double kept = a.variances.sum();
  return std::max(0.0, kept * (1.0 / a.variance_kept - 1.0)) / double(a.mean.size());
}

double priorWeight(const Model& model, const Params& params) {
  if (params.prior_weight) return *params.prior_weight;
  if (model.prior_weight) return *model.prior_weight;
  return kFallbackPriorWeight;
}

ParameterPrior::ParameterPrior(const Model& model, double weight) {
  Eigen::VectorXd appearance_variances =
      Eigen::VectorXd::Zero(model.appearance.variances.size() + 2);
  appearance_variances.head(model.appearance.variances.size()) = model.appearance.variances;
  set(model, weight, 1.0, appearance_variances);
}

ParameterPrior::ParameterPrior(const FitModel& fm, double weight) {
  set(fm.model(), weight, fm.noiseVarianceFactor(), fm.appearanceVariances());
}

void ParameterPrior::set(const Model& model, double weight, double noise_factor,
                         const Eigen::VectorXd& appearance_variances) {
  if (!isValidPriorWeight(weight))
    throw Error("the prior weight must be finite and not negative, got " + std::to_string(weight));
  const double scale = weight * residualVariance(model) * noise_factor;
  active_ = scale > 0;
  if (!active_) return;
  scale_ = scale;
  shape_ = precisions(model.is2d() ? model.pdm2d.variances : model.pdm.variances, scale);
  appearance_ = precisions(appearance_variances, scale);
}

void ParameterPrior::add(const Eigen::VectorXd& precision, const Eigen::VectorXd& x, int first,
                         bool additive, Eigen::MatrixXd* H, Eigen::VectorXd* b) {
  const Eigen::Index n = x.size();
  // Minimising ... + (x +- d)^T D (x +- d) over d adds D to H and -+ D x to b.
  H->block(first, first, n, n).diagonal() += precision;
  const Eigen::VectorXd Dx = precision.cwiseProduct(x);
  if (additive)
    b->segment(first, n) -= Dx;
  else
    b->segment(first, n) += Dx;
}

Eigen::VectorXd ParameterPrior::shrinkAppearance(const Eigen::VectorXd& c) const {
  return c.cwiseQuotient((1.0 + appearance_.array()).matrix());
}

}  // namespace aam25d
