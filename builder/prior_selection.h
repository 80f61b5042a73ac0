#pragma once
// The MAP fit's prior weight (fitter/internal/parameter_prior.h), chosen at build time the way it
// will be used: on faces the model has not seen. The training persons are split into folds; for
// each fold a model of the other persons (shape PCA and appearance PCA, the build's own
// options, the finest level alone) fits the fold's images from a perturbed start, once per
// candidate weight, and the weight whose fits land nearest the images' landmarks is kept.
// Deterministic: fixed folds, fixed starts, each fit single-threaded.
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "builder/appearance_builder.h"
#include "builder/shape_pca.h"
#include "builder/training_textures.h"
#include "common/model.h"
#include "common/shape.h"
#include "fitter/fitter.h"

namespace aam25d {

struct PriorSelectionOptions;

// One held-out image: which fold's model fits it, its landmarks and the start's landmarks.
struct HeldOutFit {
  int fold = 0;
  std::string image;
  std::vector<Eigen::Vector2d> truth;
  std::vector<Eigen::Vector2d> start;
};

// The held-out fits of every candidate weight. The fits of one weight are independent, so
// they may run anywhere: here on every core (localHeldOutFits), or as tasks on a cluster
// (python/aam25d_dask_build.py) through heldOutFitter and heldOutFitRms, as the local ones do.
class HeldOutFits {
 public:
  virtual ~HeldOutFits();
  // Each fit's landmark RMS under this prior weight, clipped at options.clip_px, in `fits`' order.
  virtual std::vector<double> rms(double weight) = 0;
};
// fold_models[k] fits the fits of fold k.
using HeldOutFitsFactory = std::function<std::unique_ptr<HeldOutFits>(
    const std::vector<std::shared_ptr<const FitModel>>& fold_models,
    const std::vector<HeldOutFit>& fits, const PriorSelectionOptions& options)>;
// images[k]: fits[k].image, decoded in grey (selectPriorWeight decodes them once, for their
// size, and keeps them for these fits).
std::unique_ptr<HeldOutFits> localHeldOutFits(
    const std::vector<std::shared_ptr<const FitModel>>& fold_models,
    const std::vector<HeldOutFit>& fits, std::vector<cv::Mat> images,
    const PriorSelectionOptions& options);

struct PriorSelectionOptions {
  int folds = 3;
  int min_persons = 6;      // fewer: no selection (the fitter's fallback weight applies)
  int max_fits = 48;        // held-out images fitted per weight, spread over the folds
  int max_iterations = 40;  // aam25d-fit's default
  double clip_px = 15;      // a fit's landmark RMS counts at most this (a lost fit is a lost fit)
  // The start: the sub-model's mean shape placed by PnP on the image's landmarks moved by this
  // share of their width, in a direction that turns with the image, and scaled by 1 +- it.
  double start_offset = 0.05;
  // Candidates: these, then the geometric midpoints around the best of them (a factor
  // sqrt(10) beyond the ends), so at most 10^3.5: a stronger prior lets the data count as fewer
  // than about 8 independent pixels of 25,000, and biases fits of the model's own instances
  // (on the fitter tests' synthetic model, 10^4 leaves fits started at the truth 0.15 px
  // farther from it than no prior; 10^3.5 at most 0.06 px).
  std::vector<double> coarse_weights = {0, 100, 1000};
  int threads = 0;                   // localHeldOutFits: fits at a time; 0 = all cores
  HeldOutFitsFactory held_out_fits;  // empty: localHeldOutFits
};

// A held-out fit's fitter: ESFA with the weight and options.max_iterations, precomputed.
Fitter heldOutFitter(const std::shared_ptr<const FitModel>& fold_model, double weight,
                     const PriorSelectionOptions& options);
// One held-out fit's landmark RMS against fit.truth from the fold model's start at fit.start,
// clipped at options.clip_px; a fit that fails (an Error) or diverges counts as clip_px.
// `image` is fit.image read in grey.
double heldOutFitRms(const Fitter& fitter, const cv::Mat& image, const HeldOutFit& fit,
                     const PriorSelectionOptions& options);

struct PriorCandidate {
  double weight = 0;
  double mean_rms_px = 0;  // of the held-out fits, each clipped at clip_px
  double within_7_5 = 0;   // share of them within 7.5 px
};

struct PriorSelectionReport {
  bool selected = false;
  std::string reason;  // why not, when not
  double weight = 0;
  int persons = 0, fits = 0;
  std::vector<PriorCandidate> candidates;  // in the order tried
};

// `shapes`: the training shapes (camera-1 frame, mm), `shape_persons[i]` the person (0, 1, ...)
// shape i shows (one shape or several per person: a multiview build's lifted expressions);
// `samples[i].group` names the person each texture shows (-1: none, always in training).
// `model` gives the camera and landmark scheme. Sets model.prior_weight when a weight was
// selected.
PriorSelectionReport selectPriorWeight(Model& model, const std::vector<Points3>& shapes,
                                       const std::vector<int>& shape_persons,
                                       const std::vector<TextureSample>& samples,
                                       const ShapePcaOptions& shape_options,
                                       const AppearanceOptions& appearance_options,
                                       const PriorSelectionOptions& options = {});

}  // namespace aam25d
