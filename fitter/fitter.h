#pragma once
// The public fitting API: fit a 2.5D AAM model file to an image (paper section 3, appendix B).
//
//   aam25d::Model model = aam25d::loadModel("face.aam25d");
//   aam25d::Fitter fitter(model);                      // precomputes; shareable across threads
//   aam25d::FitResult r = fitter.fit(image, aam25d::InitialEstimate::fromPose(...));
//
// A Fitter is immutable after construction: fit() may run on several threads at once. Each
// fit's state (p, pose offset s_psi, lambda, iterates) lives in its FitResult, never in the
// model or the fitter.
#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/model.h"
#include "common/model_file.h"
#include "fitter/algorithms.h"
#include "fitter/fit_description.h"
#include "fitter/types.h"

namespace aam25d {

class FitModel;          // precomputed, read-only fitting data of a model (internal)
struct FitterInternals;  // the library's own access (fitter/internal/fitter_internals.h)

// A first-level fit that leaves more than this share of the sampled texture unexplained (the
// square root of 1 - R^2, Fitter::FitChoice) has failed. Measured at the coarsest level:
// converged fits 0.10-0.23 on the fitter tests' renders and at most 0.45 on IMM's unseen
// persons; the fits of those renders caught in a wrong minimum 25-70 px off, 0.59-0.93.
constexpr double kFailedFitShare = 0.5;
// The same for a dense feature model (common/features.h), whose right fits leave more
// unexplained. Measured at the coarsest level on IMM's unseen persons (5 folds, 180 images,
// fits without restarts): the fits that ended within 7.5 px, 95 % at most 0.64-0.73 (ESFA, SFA,
// SIC 2D, PO 2D with dense SIFT or IGO; median 0.58-0.63); the 2D fits that ended 10 px or more
// off, 0.70-0.84 but for a few (PO 2D dense SIFT: 38 of 40 above 0.7); ESFA's and SFA's few
// misses as often below 0.65 as above.
constexpr double kFailedFeatureFitShare = 0.7;
// kFailedFitShare for a grey model, kFailedFeatureFitShare for a feature model.
double failedFitShare(FeatureType features);

class Fitter {
 public:
  // Throws Error if the model has no appearance (a shape-only model cannot be fitted), or if
  // the robust scale asks for MAD scales the model does not hold.
  explicit Fitter(Model model, Params params = {});

  // Fits `image` (8-bit or float, grey or BGR, of the model camera's size; any size for a 2D
  // model) from `start`. Throws Error on an image of another size; a fit that fails is a
  // status, not an exception.
  FitResult fit(const cv::Mat& image, const InitialEstimate& start) const;

  // Fits `image` from the likeliest of several starts (e.g. each box a face detector found):
  // every start through the first level (the coarsest, or the finest of a model without
  // levels), and the one whose fit there leaves the smallest share of the sampled texture
  // unexplained (FitChoice) on through the others. Coarse to fine (not the robust algorithms, for
  // which an occluder reads as unexplained), when even that share is above
  // failedFitShare(the model's features), that start's first level is fitted again from nearby
  // (Params::restart_failed_starts): the mean shape at its pose, moved by 15 % of the face's
  // width left, right, up and down, and 10 % nearer and farther; the best of all goes on. One
  // start, no `choice` and no restart: fit() exactly. Throws Error when `starts` is empty.
  struct FitChoice {
    size_t index = 0;            // the start the fit went on from (or whose restart it took)
    std::vector<double> shares;  // per start: the RMS of the first level's error image over
                                 // the RMS of its sampled texture about its mean, in [0, 1]
                                 // for a fit that explains something; infinite for a failure
    double share = 0;            // that of the first-level fit the fit went on from
    int restarts = 0;            // nearby restarts fitted (0 unless every start failed)
    bool restarted = false;      // the fit went on from one of them
  };
  FitResult fitBest(const cv::Mat& image, const std::vector<InitialEstimate>& starts,
                    FitChoice* choice) const;

  // The state `at` describes, without iterating: its landmarks and 3D shape, the appearance
  // parameters that best explain the image there (lambda = A^T (I(W) - A0), the start's lambda
  // ignored) and the RMS of the remaining error image. E.g. the lambda_GT of eq. 49.
  FitResult describe(const cv::Mat& image, const InitialEstimate& at) const;

  // Computes now what the algorithm's first fit would otherwise compute on first use (the
  // efficient simultaneous algorithms' gradient-basis coupling, PO 2D's projected-out images),
  // so that the first fit's time is a fit's. Optional; thread-safe.
  void precompute() const;

  const Model& model() const;
  const Params& params() const { return params_; }

 private:
  friend struct FitterInternals;
  // A shared FitModel fits with the noise model it was built with (FitModel's constructor):
  // params.pixel_noise is then not consulted.
  Fitter(std::shared_ptr<const FitModel> fit_model, Params params);
  struct LevelChain;
  std::vector<const FitModel*> levelsToFit() const;  // coarse to fine, the finest last
  LevelChain startChain(const InitialEstimate& start) const;
  // `features`: the level's feature image (FitModel::featuresOf of the image smoothed for it).
  void fitNextLevel(const FitModel& level, const cv::Mat& features, LevelChain* chain) const;
  FitResult finishChain(LevelChain* chain) const;

  std::shared_ptr<const FitModel> fit_model_;
  Params params_;
};

}  // namespace aam25d
