#pragma once
// Step 3 of a 2.5D iteration: the gradient the steepest-descent images are built from, and
// its coupling with the appearance basis, B^T A, that the simultaneous algorithms' normal
// equations need. Two policies, chosen once per fit from the algorithm's GradientSource:
//   ImageGradient       the input image's gradient sampled at W(x) (SFA, NFA, RSFA, RNFA;
//                       eqs. 14, 21);
//   AppearanceGradient  the gradient of the model appearance in the texture frame mapped into
//                       image pixels (the efficient algorithms: of A(lambda) for ESFA/ERSFA,
//                       eqs. 28-29, of A0 for ENFA/ERNFA, eq. 30), the frame map chosen by
//                       Params::efficient_gradient.
#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "fitter/internal/fit_model.h"
#include "fitter/internal/warp_evaluation.h"
#include "fitter/types.h"

namespace aam25d {

struct Gradient {
  Eigen::Matrix2Xf image;  // per pixel, camera pixels
  // AppearanceGradient: per triangle, frame from image pixels (one entry per triangle).
  std::vector<Eigen::Matrix2f> frame_from_image;
};

class GradientPolicy {
 public:
  virtual ~GradientPolicy() = default;
  // The gradient at the warp `ev`; `appearance` is the texture whose gradient the efficient
  // algorithms take (null: A0's, precomputed).
  virtual Gradient compute(const WarpEvaluation& ev, const Eigen::VectorXf* appearance) const = 0;
  // B^T A over all pixels (2v x M) for that gradient; `lambda` the current appearance.
  virtual Eigen::MatrixXd basisCoupling(const Gradient& gradient,
                                        const Eigen::VectorXd& lambda) const = 0;
};

// The policy `source` names; `features` is the feature image the fit samples (FitModel::
// featuresOf; ImageGradient differentiates each channel once).
std::unique_ptr<GradientPolicy> makeGradientPolicy(const FitModel& fm, const Params& params,
                                                   const cv::Mat& features);

// What the policy of `params.algorithm` precomputes in the FitModel on first use (so that a
// fitter's first fit is timed as any other).
void precomputeGradientCoupling(const FitModel& fm, const Params& params);

}  // namespace aam25d
