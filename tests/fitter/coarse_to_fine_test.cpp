// Coarse-to-fine levels (Model::coarse_levels, issue 14): the fixture model's levels on renders
// of its own instances, from starts farther off than the algorithm tests use.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "common/model_levels.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "test_data.h"

namespace aam25d {
namespace {

// `truth` moved in the image by `shift` of the face width in a random direction and scaled by
// 1 +- `scale` (the depth changed), the shape and appearance at the mean: a detection's error.
InitialEstimate displacedStart(const Model& model, const ModelInstance& truth, double shift,
                               double scale, std::mt19937& rng) {
  const std::vector<Eigen::Vector2d> points = instanceLandmarks(model, truth);
  double lo = points[0].x(), hi = points[0].x();
  for (const Eigen::Vector2d& p : points) lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
  std::uniform_real_distribution<double> angle(0, 2 * M_PI);
  std::uniform_int_distribution<int> sign(0, 1);
  const double a = angle(rng), z = truth.pose.t.z();
  const double shift_mm = shift * (hi - lo) * z / model.camera.K(0, 0);
  RigidTransform pose = truth.pose;
  pose.t.x() += shift_mm * std::cos(a);
  pose.t.y() += shift_mm * std::sin(a);
  pose.t *= 1 / (1 + (sign(rng) ? scale : -scale));  // along the ray: the image scales
  return InitialEstimate::fromPose(pose);
}

// Fits from the starts `startOf(truth, rng)` gives, 5 on each of 10 renders, once coarse to
// fine and once with the finest level alone; `check` sees each coarse-to-fine result. Without
// the prior, whose build-time weight on these near-noiseless renders is a near tie (31.6 or
// 3162 by a hundredth of a pixel) and, when large, holds both fits near the mean.
struct LevelComparison {
  int converged = 0, converged_finest = 0, trials = 0;  // within 1 px of the truth
};

template <typename StartOf, typename Check>
LevelComparison compareWithTheFinestLevel(const Model& model, StartOf startOf, Check check) {
  Params level_params;
  level_params.prior_weight = 0;
  const Fitter levels(model, level_params);
  Params finest_params = level_params;
  finest_params.coarse_to_fine = false;
  const Fitter finest(model, finest_params);
  std::mt19937 rng(29);
  LevelComparison c;
  for (int i = 0; i < 10; ++i) {
    const ModelInstance truth = test::randomInstance(model, rng);
    const cv::Mat image = test::renderForTest(model, truth, 500 + i);
    const std::vector<Eigen::Vector2d> truth_2d = instanceLandmarks(model, truth);
    for (int j = 0; j < 5; ++j) {
      const InitialEstimate start = startOf(truth, rng);
      const FitResult r = levels.fit(image, start);
      check(r);
      ++c.trials;
      c.converged += pointRms(r.landmarks, truth_2d) <= 1.0;
      c.converged_finest += pointRms(finest.fit(image, start).landmarks, truth_2d) <= 1.0;
    }
  }
  return c;
}

// The paper's perturbation (eqs. 48-49) at k = 3, three times the algorithm tests' k = 1
// (fitter_synthetic_test.cpp). Measured on the fixture model (two coarse levels), no prior: 50 of
// 50 within 1 px coarse to fine, 35 of 50 with the finest level alone. Without the restarts
// (Params::restart_failed_starts) 41 of 50: the misses ended 25-45 px off in a wrong minimum of
// the coarsest level already, each leaving 0.59-0.86 of the image unexplained there (the
// converged 0.10-0.23); a third, coarser level (aam25d-build --levels 700,2500,8000) had given
// 42. Hence the bounds: the 90 %, and 10 points above the finest alone.
TEST(FitterCoarseToFine, WidensTheCaptureRangeOfThreeTimesFartherStarts) {
  const Model& model = test::fitFixtureModel();
  ASSERT_GE(levelCount(model), 2) << "the fixture model was built without coarse levels";
  const LevelComparison c = compareWithTheFinestLevel(
      model,
      [&](const ModelInstance& truth, std::mt19937& rng) {
        const ModelInstance perturbed = test::perturbed(model, truth, 3.0, rng);
        return InitialEstimate{perturbed.pose, perturbed.p, perturbed.lambda};
      },
      [&](const FitResult& r) {
        EXPECT_EQ(static_cast<int>(r.level_iterations.size()), levelCount(model));
        int sum = 0;
        for (int n : r.level_iterations) sum += n;
        EXPECT_EQ(sum, r.iterations);
        EXPECT_EQ(r.cost.size(), static_cast<size_t>(r.iterations));
      });
  std::printf("coarse to fine: %d/%d within 1 px; the finest level alone: %d/%d\n", c.converged,
              c.trials, c.converged_finest, c.trials);
  EXPECT_GE(c.converged, c.trials * 9 / 10);
  EXPECT_GE(c.converged, c.converged_finest + c.trials / 10);
}

// From a pose shifted by 10 % of the face width and scaled by 10 % (twice the prior
// selection's perturbation), the levels bring more fits home than the finest level alone
// (measured: 50 against 25 of 50; 37 without the restarts).
TEST(FitterCoarseToFine, RecoversMoreDisplacedPoses) {
  // The same code paths as the test above: the sanitizer run (quick mode) saves its two minutes.
  if (test::quickMode()) GTEST_SKIP() << "quick mode: covered by the k = 3 test's code paths";
  const Model& model = test::fitFixtureModel();
  const LevelComparison c = compareWithTheFinestLevel(
      model,
      [&](const ModelInstance& truth, std::mt19937& rng) {
        return displacedStart(model, truth, 0.10, 0.10, rng);
      },
      [](const FitResult&) {});
  std::printf("displaced poses: %d/%d within 1 px coarse to fine, %d/%d the finest alone\n",
              c.converged, c.trials, c.converged_finest, c.trials);
  EXPECT_GE(c.converged, c.converged_finest + c.trials / 10);
}

// The restarts happen only where the coarsest level failed (its share above kFailedFitShare),
// seven of them, and bring more fits home; elsewhere the fit is the one without them exactly.
TEST(FitterCoarseToFine, RestartsOnlyWhereTheCoarsestLevelFailed) {
  const Model& model = test::fitFixtureModel();
  Params with;
  with.prior_weight = 0;
  Params without = with;
  without.restart_failed_starts = false;
  const Fitter a(model, with), b(model, without);
  std::mt19937 rng(37);
  int restarted = 0, converged_with = 0, converged_without = 0, trials = 0;
  for (int i = 0; i < 8; ++i) {
    const ModelInstance truth = test::randomInstance(model, rng);
    const cv::Mat image = test::renderForTest(model, truth, 300 + i);
    const std::vector<Eigen::Vector2d> truth_2d = instanceLandmarks(model, truth);
    for (int j = 0; j < 2; ++j, ++trials) {
      const InitialEstimate start = displacedStart(model, truth, 0.2, 0.1, rng);
      Fitter::FitChoice ca, cb;
      const FitResult ra = a.fitBest(image, {start}, &ca);
      const FitResult rb = b.fitBest(image, {start}, &cb);
      EXPECT_EQ(cb.restarts, 0);
      EXPECT_FALSE(cb.restarted);
      ASSERT_EQ(ca.shares.size(), 1u);
      EXPECT_EQ(ca.shares, cb.shares);  // the same first level
      EXPECT_LE(ca.share, ca.shares[0]);
      if (ca.shares[0] > kFailedFitShare) {
        EXPECT_EQ(ca.restarts, 7);
        restarted += ca.restarted;
      } else {
        EXPECT_EQ(ca.restarts, 0);
        EXPECT_EQ(pointRms(ra.landmarks, rb.landmarks), 0.0);
      }
      converged_with += pointRms(ra.landmarks, truth_2d) <= 1.0;
      converged_without += pointRms(rb.landmarks, truth_2d) <= 1.0;
    }
  }
  std::printf("poses 20 %% off: %d/%d within 1 px with restarts (%d restarted), %d without\n",
              converged_with, trials, restarted, converged_without);
  EXPECT_GT(restarted, 0);
  EXPECT_GT(converged_with, converged_without);
}

// A one-level fit (Params::coarse_to_fine off) is the finest level's fit exactly, and a model
// without levels fits the same either way.
TEST(FitterCoarseToFine, TheFinestLevelAloneIsTheOneLevelFit) {
  const Model& model = test::fitFixtureModel();
  Model one_level = model;
  one_level.coarse_levels.clear();
  std::mt19937 rng(31);
  const ModelInstance truth = test::randomInstance(model, rng);
  const cv::Mat image = test::renderForTest(model, truth, 7);
  const InitialEstimate start = displacedStart(model, truth, 0.05, 0.05, rng);
  Params finest_params;
  finest_params.coarse_to_fine = false;
  const FitResult a = Fitter(model, finest_params).fit(image, start);
  const FitResult b = Fitter(one_level).fit(image, start);
  ASSERT_EQ(a.landmarks.size(), b.landmarks.size());
  EXPECT_EQ(pointRms(a.landmarks, b.landmarks), 0.0);
  EXPECT_EQ(a.level_iterations, std::vector<int>{a.iterations});
}

}  // namespace
}  // namespace aam25d
