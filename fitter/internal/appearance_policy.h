#pragma once
// Steps 2 and 5 of a 2.5D iteration, the two places where the algorithms differ in how they
// treat the appearance parameters lambda: forming the error image and solving for the
// increment. One policy per treatment, chosen once per fit from the algorithm's row:
//   Simultaneous         lambda solved with p and q in one system (SFA, ESFA, RSFA, ERSFA):
//                        E = A0 + A lambda - I(W) (eqs. 18, 37), SD = [B V, -A] (eqs. 14, 29);
//   Projected            lambda projected out each iteration (NFA, ENFA): lambda = A^T (I(W) -
//                        A0) (eqs. 23, 25, 26), then the shape/pose system alone (eq. 27);
//   RobustNormalisation  the weighted least-squares lambda (RNFA, ERNFA; eqs. 38-40), then the
//                        weighted shape/pose system (eq. 36).
#include <Eigen/Core>
#include <memory>
#include <string>

#include "fitter/internal/fit_driver.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/gradient_policy.h"
#include "fitter/internal/parameter_prior.h"
#include "fitter/internal/robust_weighting.h"
#include "fitter/internal/warp_evaluation.h"

namespace aam25d {

// What the error-image step leaves for the rest of the iteration.
struct ErrorImage {
  Eigen::VectorXf appearance;  // A0 + A lambda
  Eigen::VectorXf error;       // E = A0 + A lambda - I(W)
  Eigen::VectorXd AtE;         // A^T E (Simultaneous without weights: from the same pass)
  bool weighted = false;
  RobustWeights robust;  // when weighted
  const Eigen::VectorXf* weights() const { return weighted ? &robust.weights : nullptr; }
};

// The shape/pose part of the normal equations, V^T B^T W B V and V^T B^T W E, and V.
struct ShapePoseSystem {
  Eigen::MatrixXd V;
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
};

// The increment's system with the appearance block eliminated (its Schur complement), for a fit
// whose shape/pose parameters several such systems share (fitter/multiview_fitter.h): H d = b
// for the shape/pose increment d, then the appearance increment lambda_base - lambda_of_warp d
// (both empty when lambda is not solved for).
struct ReducedSystem {
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
  Eigen::MatrixXd lambda_of_warp;
  Eigen::VectorXd lambda_base;
};

class AppearancePolicy {
 public:
  virtual ~AppearancePolicy() = default;
  // E at the warp `ev` (and lambda, for the normalisation policies). Returns why the iteration
  // cannot go on, or an empty string.
  virtual std::string formErrorImage(const WarpEvaluation& ev, FitState* state,
                                     ErrorImage* out) const = 0;
  // The texture whose gradient the efficient algorithms use: A(lambda) or A0 (null).
  virtual const Eigen::VectorXf* gradientTexture(const ErrorImage& e) const = 0;
  virtual Increment solve(const ShapePoseSystem& system, const Gradient& gradient,
                          const GradientPolicy& gradient_policy, const ErrorImage& e,
                          const FitState& state) const = 0;
  // The same increment as solve(), with lambda's block eliminated: solving ReducedSystem::H d =
  // b and back-substituting gives solve()'s increment up to rounding.
  virtual ReducedSystem reduce(const ShapePoseSystem& system, const Gradient& gradient,
                               const GradientPolicy& gradient_policy, const ErrorImage& e,
                               const FitState& state) const = 0;
  // Before a state's error is reported: the lambda the policy would use for its geometry.
  virtual void prepareReport(const WarpEvaluation&, FitState*) const {}
};

// `weighting` null: least squares; otherwise it must outlive the policy, as must `prior`
// (the MAP fit's prior on lambda, inactive for the maximum-likelihood fit).
std::unique_ptr<AppearancePolicy> makeAppearancePolicy(const FitModel& fm, const Params& params,
                                                       const RobustWeighting* weighting,
                                                       const ParameterPrior& prior);

}  // namespace aam25d
