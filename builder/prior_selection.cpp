#include "builder/prior_selection.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <memory>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "builder/shape_model_builder.h"
#include "builder/training_fits.h"
#include "common/error.h"
#include "common/image_file.h"
#include "common/progress.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"
#include "fitter/internal/fitter_internals.h"

namespace aam25d {
namespace {

// The landmarks moved and scaled about their centre: a start as far off as a detector's.
std::vector<Eigen::Vector2d> perturbedStart(const std::vector<Eigen::Vector2d>& v, int index,
                                            double share) {
  Eigen::Vector2d lo = v[0], hi = v[0];
  for (const Eigen::Vector2d& p : v) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector2d centre = 0.5 * (lo + hi);
  const double angle = 2.39996323 * index;  // the golden angle: directions spread evenly
  const Eigen::Vector2d shift =
      share * (hi.x() - lo.x()) * Eigen::Vector2d(std::cos(angle), std::sin(angle));
  const double scale = 1 + (index % 2 ? share : -share);
  std::vector<Eigen::Vector2d> out;
  for (const Eigen::Vector2d& p : v) out.push_back(centre + scale * (p - centre) + shift);
  return out;
}

// The model of every person outside `fold` (persons p with p % folds == fold are held out).
std::shared_ptr<const FitModel> foldModel(const Model& full, const std::vector<Points3>& shapes,
                                          const std::vector<int>& shape_persons,
                                          const std::vector<TextureSample>& samples, int fold,
                                          int folds, const ShapePcaOptions& shape_options,
                                          const AppearanceOptions& appearance_options) {
  std::vector<Points3> kept_shapes;
  for (size_t i = 0; i < shapes.size(); ++i)
    if (shape_persons[i] % folds != fold) kept_shapes.push_back(shapes[i]);
  std::vector<TextureSample> kept_samples;
  for (const TextureSample& s : samples)
    if (s.group < 0 || s.group % folds != fold) kept_samples.push_back(s);
  ShapeModelBuild build = buildShapeModel(kept_shapes, full.camera, full.landmark_scheme,
                                          shape_options, !full.contour_curves.empty());
  // The finest level alone: the weight is the finest level's (the coarse levels scale it by
  // their pixel counts, docs/fitting-core.md), and from starts this near the levels end where the
  // finest level alone does (exp7: 74.4 against 75.0 %), at a third of the build and fit time.
  AppearanceOptions finest = appearance_options;
  finest.coarse_levels.clear();
  addAppearance(build.model, kept_samples, finest);
  return std::make_shared<const FitModel>(std::move(build.model));
}

// The geometric midpoints between the sorted candidate `b` and its neighbours; beyond the
// ends (or towards 0) a factor sqrt(10), the coarse grid's half step.
std::vector<double> refinements(const std::vector<double>& sorted, size_t b) {
  const double w = sorted[b], half = std::sqrt(10.0);
  if (w == 0)
    return sorted.size() > 1 ? std::vector<double>{sorted[1] / half} : std::vector<double>{};
  return {b > 0 && sorted[b - 1] > 0 ? std::sqrt(sorted[b - 1] * w) : w / half,
          b + 1 < sorted.size() ? std::sqrt(w * sorted[b + 1]) : w * half};
}

// The held-out fits on this machine's cores: every weight's fits in parallel (one
// single-threaded fit per thread) on the images decoded once.
class LocalHeldOutFits : public HeldOutFits {
 public:
  LocalHeldOutFits(const std::vector<std::shared_ptr<const FitModel>>& fold_models,
                   const std::vector<HeldOutFit>& fits, std::vector<cv::Mat> images,
                   const PriorSelectionOptions& options)
      : fold_models_(fold_models), fits_(fits), options_(options), images_(std::move(images)) {
    if (images_.size() != fits_.size())
      throw Error("prior weight: " + std::to_string(images_.size()) + " images for " +
                  std::to_string(fits_.size()) + " held-out fits");
  }

  std::vector<double> rms(double weight) override {
    std::vector<Fitter> fitters;
    for (const auto& fm : fold_models_) fitters.push_back(heldOutFitter(fm, weight, options_));
    const int n = static_cast<int>(fits_.size());
    std::vector<double> out(n, options_.clip_px);
    // No exception may leave the parallel loop: anything heldOutFitRms does not count as a lost
    // fit is a bug, kept and thrown after the loop instead of hidden.
    std::exception_ptr bug;
#ifdef _OPENMP
    const int threads = options_.threads > 0 ? options_.threads : omp_get_num_procs();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
#endif
    for (int j = 0; j < n; ++j) {
      try {
        out[j] = heldOutFitRms(fitters[fits_[j].fold], images_[j], fits_[j], options_);
      } catch (...) {
#ifdef _OPENMP
#pragma omp critical(prior_selection_bug)
#endif
        if (!bug) bug = std::current_exception();
      }
    }
    if (bug) std::rethrow_exception(bug);
    return out;
  }

 private:
  std::vector<std::shared_ptr<const FitModel>> fold_models_;
  std::vector<HeldOutFit> fits_;
  PriorSelectionOptions options_;
  std::vector<cv::Mat> images_;
};

}  // namespace

HeldOutFits::~HeldOutFits() = default;

std::unique_ptr<HeldOutFits> localHeldOutFits(
    const std::vector<std::shared_ptr<const FitModel>>& fold_models,
    const std::vector<HeldOutFit>& fits, std::vector<cv::Mat> images,
    const PriorSelectionOptions& options) {
  return std::make_unique<LocalHeldOutFits>(fold_models, fits, std::move(images), options);
}

Fitter heldOutFitter(const std::shared_ptr<const FitModel>& fold_model, double weight,
                     const PriorSelectionOptions& options) {
  Params params;
  params.algorithm = Algorithm::kEsfa;
  params.max_iterations = options.max_iterations;
  params.prior_weight = weight;
  Fitter fitter = FitterInternals::sharing(fold_model, params);
  fitter.precompute();
  return fitter;
}

double heldOutFitRms(const Fitter& fitter, const cv::Mat& image, const HeldOutFit& fit,
                     const PriorSelectionOptions& options) {
  try {
    const FitResult r = fitter.fit(image, initialEstimateFromLandmarks(fitter.model(), fit.start));
    if (r.status != FitStatus::kDiverged && r.landmarks.size() == fit.truth.size())
      return std::min(options.clip_px, pointRms(r.landmarks, fit.truth));
  } catch (const Error&) {
  }
  return options.clip_px;  // a fit that fails counts as lost
}

PriorSelectionReport selectPriorWeight(Model& model, const std::vector<Points3>& shapes,
                                       const std::vector<int>& shape_persons,
                                       const std::vector<TextureSample>& samples,
                                       const ShapePcaOptions& shape_options,
                                       const AppearanceOptions& appearance_options,
                                       const PriorSelectionOptions& options) {
  PriorSelectionReport report;
  if (shape_persons.size() != shapes.size())
    throw Error("selectPriorWeight: one person per shape expected");
  report.persons =
      shape_persons.empty() ? 0 : *std::max_element(shape_persons.begin(), shape_persons.end()) + 1;
  const int folds = options.folds;
  if (report.persons < std::max(options.min_persons, 2 * folds)) {
    report.reason = std::to_string(report.persons) + " persons (at least " +
                    std::to_string(std::max(options.min_persons, 2 * folds)) + " needed)";
    return report;
  }
  // The held-out images: taken by the model's camera, of a person (group).
  std::vector<int> candidates;
  for (size_t i = 0; i < samples.size(); ++i)
    if (samples[i].view == 0 && samples[i].group >= 0 && samples[i].group < report.persons)
      candidates.push_back(static_cast<int>(i));
  std::vector<HeldOutFit> fits;
  std::vector<cv::Mat> images;  // fits[k]'s, in grey, for the fits made here
  for (int i : evenlySpread(candidates, options.max_fits)) {
    const TextureSample& s = samples[i];
    HeldOutFit f;
    f.fold = s.group % folds;
    f.image = s.image;
    // Only the model camera's images.
    cv::Mat image = readImageFile(s.image, ImageMode::kGrey);
    if (image.cols != model.camera.width || image.rows != model.camera.height) continue;
    f.truth = s.vertices;
    f.start = perturbedStart(s.vertices, static_cast<int>(fits.size()), options.start_offset);
    fits.push_back(std::move(f));
    // Fits elsewhere read the image themselves: nothing held for them.
    if (!options.held_out_fits) images.push_back(std::move(image));
  }
  if (fits.size() < 6) {
    report.reason = std::to_string(fits.size()) + " held-out images (at least 6 needed)";
    return report;
  }
  report.fits = static_cast<int>(fits.size());

  ProgressLine progress("prior weight: fold models");
  std::vector<std::shared_ptr<const FitModel>> fold_models;
  for (int k = 0; k < folds; ++k) {
    fold_models.push_back(foldModel(model, shapes, shape_persons, samples, k, folds, shape_options,
                                    appearance_options));
    progress.update(k + 1, folds);
  }
  progress.finish();
  const std::unique_ptr<HeldOutFits> held_out =
      options.held_out_fits ? options.held_out_fits(fold_models, fits, options)
                            : localHeldOutFits(fold_models, fits, std::move(images), options);

  ProgressLine fitting("prior weight: held-out fits");
  auto evaluate = [&](double weight) {
    const std::vector<double> rms = held_out->rms(weight);
    if (rms.size() != fits.size())
      throw Error("prior weight: " + std::to_string(rms.size()) + " held-out fits came back of " +
                  std::to_string(fits.size()));
    const int n = static_cast<int>(fits.size());
    PriorCandidate c;
    c.weight = weight;
    for (double e : rms) {
      c.mean_rms_px += e / n;
      c.within_7_5 += (e < 7.5) / double(n);
    }
    report.candidates.push_back(c);
    fitting.update(static_cast<int>(report.candidates.size()),
                   static_cast<int>(options.coarse_weights.size()) + 2);
  };
  for (double w : options.coarse_weights) evaluate(w);
  // The best coarse weight (the smaller on a tie), then the midpoints on either side of it.
  auto best = [&] {
    size_t b = 0;
    for (size_t i = 1; i < report.candidates.size(); ++i)
      if (report.candidates[i].mean_rms_px < report.candidates[b].mean_rms_px ||
          (report.candidates[i].mean_rms_px == report.candidates[b].mean_rms_px &&
           report.candidates[i].weight < report.candidates[b].weight))
        b = i;
    return report.candidates[b];
  };
  std::vector<double> sorted = options.coarse_weights;
  std::sort(sorted.begin(), sorted.end());
  const size_t at = std::find(sorted.begin(), sorted.end(), best().weight) - sorted.begin();
  for (double w : refinements(sorted, at))
    if (std::none_of(report.candidates.begin(), report.candidates.end(),
                     [&](const PriorCandidate& c) { return c.weight == w; }))
      evaluate(w);
  fitting.finish();
  report.selected = true;
  report.weight = best().weight;
  model.prior_weight = report.weight;
  return report;
}

}  // namespace aam25d
