// The algorithms on renders of the fixture model's own instances with known parameters, from
// starts perturbed by the paper's eqs. 48-49 (section 6.1).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <ostream>
#include <random>

#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "datasets/experiment_measures.h"
#include "test_data.h"

namespace aam25d {
namespace {

struct TrialStats {
  int trials = 0, converged = 0;
  double shape_mm_sum = 0;
  int shape_count = 0;
  double iterations = 0;
};

// `images` ground-truth renders x `per_image` perturbed starts at scale k; quick mode (the
// sanitizer run) renders a third of the images.
TrialStats runTrials(Algorithm algorithm, int images, int per_image, double k, unsigned seed,
                     int max_iterations) {
  if (test::quickMode()) images = std::max(1, images / 3);
  const Model& model = test::fitFixtureModel();
  Params params;
  params.algorithm = algorithm;
  params.max_iterations = max_iterations;
  // The paper's algorithms as it states them (maximum likelihood, one level): tests/fitter/
  // parameter_prior_test.cpp and coarse_to_fine_test.cpp check what the defaults do to them.
  // The noise model is the default (per sample), as the fixture model has the default band.
  params.prior_weight = 0;
  params.coarse_to_fine = false;
  const Fitter fitter(model, params);
  std::mt19937 rng(seed);
  TrialStats s;
  for (int i = 0; i < images; ++i) {
    const ModelInstance truth = test::randomInstance(model, rng);
    const cv::Mat image = test::renderForTest(model, truth, seed * 100 + i);
    const std::vector<Eigen::Vector2d> truth_2d = instanceLandmarks(model, truth);
    const Eigen::Matrix3Xd truth_3d = instanceCameraPoints(model, truth);
    for (int j = 0; j < per_image; ++j) {
      const ModelInstance start = test::perturbed(model, truth, k, rng);
      const FitResult r = fitter.fit(image, {start.pose, start.p, start.lambda});
      ++s.trials;
      if (pointRms(r.landmarks, truth_2d) <= 1.0) {
        ++s.converged;
        s.shape_mm_sum += shapeRms3d(r.shape_camera, truth_3d);
        ++s.shape_count;
        s.iterations += r.iterations;
      }
    }
  }
  std::printf("%s k=%.1f: %d/%d within 1 px, mean 3D error %.2f mm, mean iterations %.1f\n",
              algorithmName(algorithm).c_str(), k, s.converged, s.trials,
              s.shape_count ? s.shape_mm_sum / s.shape_count : 0.0,
              s.converged ? s.iterations / s.converged : 0.0);
  return s;
}

// One row per algorithm: renders, seed, iteration limit, the share that must end within 1 px
// and the bound on their mean 3D error (eq. 50).
struct ConvergenceCase {
  Algorithm algorithm;
  int images;
  unsigned seed;
  int max_iterations;
  int min_converged_percent;
  double max_shape_mm;
};

// The robust algorithms on unoccluded renders, with their default scale (the largest 10 % of
// |E| are outliers in every iteration): they give up a tenth of the pixels, not convergence,
// but take smaller steps (the largest errors, which pull hardest, are the ones dropped), hence
// 60 iterations. Depth is what they lose: 2.9-3.8 mm of 3D error here against 0.5-1.4 mm for
// the least-squares fits (with the model's MAD scales instead, 0.4-2.0 mm, but 45-56 of 60
// converge), hence the wider 3D bound.
// ESFA with the default per-sample noise: 92 of 100 within 1 px (the misses 4-12 px off at the
// iteration limit), against 100 with one variance (where SFA gets 85 over the band's random
// backgrounds). Presumably the weights, which discount the samples the training fits left large
// residuals at (the edges of eyes, brows and mouth, most of the alignment signal), cost ESFA's
// Jacobian of the model's own gradients more than SFA's of the image's (not measured apart).
// Hence ESFA's bound is the one the normalisation algorithms have.
const ConvergenceCase kConvergenceCases[] = {
    {Algorithm::kEsfa, 20, 11, 30, 85, 2.0},  {Algorithm::kSfa, 20, 12, 30, 95, 2.0},
    {Algorithm::kEnfa, 20, 13, 30, 85, 2.0},  {Algorithm::kNfa, 20, 14, 30, 85, 2.0},
    {Algorithm::kErsfa, 12, 15, 60, 85, 5.0}, {Algorithm::kRsfa, 12, 16, 60, 85, 5.0},
    {Algorithm::kErnfa, 12, 17, 60, 85, 5.0}, {Algorithm::kRnfa, 12, 18, 60, 85, 5.0},
};

void PrintTo(const ConvergenceCase& c, std::ostream* os) { *os << algorithmName(c.algorithm); }

class FitterSynthetic : public ::testing::TestWithParam<ConvergenceCase> {};

TEST_P(FitterSynthetic, ConvergesFromPerturbedStarts) {
  const ConvergenceCase& c = GetParam();
  const TrialStats s = runTrials(c.algorithm, c.images, 5, 1.0, c.seed, c.max_iterations);
  EXPECT_GE(s.converged, s.trials * c.min_converged_percent / 100);
  EXPECT_LT(s.shape_mm_sum / std::max(1, s.shape_count), c.max_shape_mm);
}

INSTANTIATE_TEST_SUITE_P(EveryAlgorithm, FitterSynthetic, ::testing::ValuesIn(kConvergenceCases),
                         [](const ::testing::TestParamInfo<ConvergenceCase>& info) {
                           return algorithmName(info.param.algorithm);
                         });

}  // namespace
}  // namespace aam25d
