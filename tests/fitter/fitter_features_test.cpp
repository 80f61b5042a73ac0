// The fit on feature appearance (common/features.h): the steepest-descent images of every
// channel against finite differences of the warped feature image, and the algorithms on renders
// of the fixture's instances with known parameters, fitted by IGO and dense-SIFT models of the
// same shape model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>

#include "builder/appearance_builder.h"
#include "common/model_levels.h"
#include "common/warp.h"
#include "common/warp_jacobian.h"
#include "datasets/synthetic_render.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "fitter/internal/fit_driver.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/gradient_policy.h"
#include "fitter/internal/pose.h"
#include "fitter/internal/warp_evaluation.h"
#include "test_data.h"

namespace aam25d {
namespace {

class FeatureJacobian : public ::testing::TestWithParam<FeatureType> {};

// SD(x) = grad F_c(W(x)) . dW/d(p, q) (eqs. 14, 41-46) for every channel c of the feature image F
// against d/d(p, q) F_c(W(x; p, q)) by central differences, the pose increment folded as the
// fitter folds it. The image and its feature image are smoothed so that the differences
// measure the derivative, not the bilinear interpolation's kinks (an orientation turns fast
// where the gradient is weak: unsmoothed IGO differs from its differences by 45 %, grey by 10).
TEST_P(FeatureJacobian, SteepestDescentImagesMatchFiniteDifferencesPerChannel) {
  const Model& grey = test::fitFixtureModel();
  const FitModel fm(test::withFeatureLayout(grey, GetParam()));
  std::mt19937 rng(4);
  const ModelInstance truth = test::randomInstance(grey, rng, 0.5, 0.5, 12);
  cv::Mat smooth;
  cv::GaussianBlur(toGreyFloat(test::renderForTest(grey, truth, 9)), smooth, cv::Size(), 2.0);
  cv::Mat features;
  cv::GaussianBlur(fm.featuresOf(smooth), features, cv::Size(), 3.0);
  ASSERT_EQ(features.channels(), fm.channelCount());

  FitState st;
  st.p = truth.p;
  st.lambda = Eigen::VectorXd::Zero(fm.appearanceCount());
  st.offset = grey.base_pose.inverse() * truth.pose;
  Params params;
  params.algorithm = Algorithm::kSfa;  // the image's gradient
  const WarpEvaluation ev = evaluateWarp25d(fm, features, st, 1.0);
  ASSERT_TRUE(ev.failure.empty()) << ev.failure;
  const Eigen::Matrix2Xf g = makeGradientPolicy(fm, params, features)->compute(ev, nullptr).image;
  const VertexJacobians vj = posedVertexJacobians(grey, st.p, st.offset);
  const WarpJacobians J = warpJacobians(fm.frame(), vj);
  const int n = fm.pixelCount(), P = fm.shapeCount() + 6;

  // Parameter k moved by h: shape modes by a hundredth of their sd, the rotation by 1e-4 rad,
  // the translation by 0.01 mm.
  auto warped = [&](int k, double h) {
    FitState s = st;
    if (k < fm.shapeCount()) {
      s.p[k] += h;
    } else {
      Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero();
      q[k - fm.shapeCount()] = h;
      s.offset = foldIncrement(st.offset, q);
    }
    return evaluateWarp25d(fm, features, s, 1.0).warped;
  };
  for (int k = 0; k < P; ++k) {
    if (k >= 3 && k < fm.shapeCount()) continue;  // the first three modes and the pose
    const bool shape = k < fm.shapeCount(), rotation = !shape && k < fm.shapeCount() + 3;
    const double h = shape ? 0.01 * std::sqrt(grey.pdm.variances[k]) : rotation ? 1e-4 : 1e-2;
    const Eigen::VectorXf fd = (warped(k, h) - warped(k, -h)) / static_cast<float>(2 * h);
    for (int c = 0; c < fm.channelCount(); ++c) {
      double num = 0, den = 0;
      for (int i = 0; i < n; ++i) {
        const int s = c * n + i;
        const Eigen::Vector2d dW = k < fm.shapeCount()
                                       ? Eigen::Vector2d(J.dp(2 * i, k), J.dp(2 * i + 1, k))
                                       : Eigen::Vector2d(J.dq(2 * i, k - fm.shapeCount()),
                                                         J.dq(2 * i + 1, k - fm.shapeCount()));
        const double sd = g.col(s).cast<double>().dot(dW);
        num += std::pow(fd[s] - sd, 2);
        den += std::pow(double(fd[s]), 2);
      }
      ASSERT_GT(den, 0) << "channel " << c << " does not move with parameter " << k;
      EXPECT_LT(std::sqrt(num / den), 0.1) << "channel " << c << ", parameter " << k;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(FeatureTypes, FeatureJacobian,
                         ::testing::Values(FeatureType::kGrey, FeatureType::kIgo,
                                           FeatureType::kDsift),
                         [](const ::testing::TestParamInfo<FeatureType>& info) {
                           return featureName(info.param);
                         });

struct FeatureCase {
  FeatureType features;
  Algorithm algorithm;
  int max_iterations;
  int min_converged_percent;
};

void PrintTo(const FeatureCase& c, std::ostream* os) {
  *os << featureName(c.features) << "_" << algorithmName(c.algorithm);
}

class FeatureFit : public ::testing::TestWithParam<FeatureCase> {};

// Renders of the grey fixture's instances (true shape and pose known), fitted by the feature
// model of the same shape model. The feature model explains a render of a grey instance only
// approximately (its appearance was learned from the fixture's captures), so its optimum lies
// near the truth, not on it: the fit from the true parameters must end within 2.5 px of the
// truth (median; measured 0.4-0.6 px for IGO, 0.8-1.2 for dense SIFT's half-resolution
// frame), and a fit from the paper's perturbed starts (eqs. 48-49, k = 1; the appearance at its
// mean) converges when it ends within 0.5 px of that fit.
TEST_P(FeatureFit, ConvergesFromPerturbedStarts) {
  const FeatureCase& c = GetParam();
  // Rendered from the grey appearance built as the feature models are (no outline band: a
  // render's band would paint the fixture's band appearance, which the feature models do not
  // hold, around every face).
  const Model& grey = test::featureFixtureModel(FeatureType::kGrey);
  const Model& model = test::featureFixtureModel(c.features);
  ASSERT_EQ(model.appearance.mean.size(),
            static_cast<Eigen::Index>(model.base_mesh.pixels.size()) * model.channelCount());
  // The builder's default frame for the type (builder/appearance_builder.h).
  EXPECT_NEAR(double(model.base_mesh.pixels.size()), defaultTargetPixels(c.features),
              0.1 * defaultTargetPixels(c.features));
  Params params;
  params.algorithm = c.algorithm;
  params.max_iterations = c.max_iterations;
  params.prior_weight = 0;
  params.coarse_to_fine = false;
  const Fitter fitter(model, params);
  std::mt19937 rng(21);
  const int images = test::quickMode() ? 2 : 10, per_image = 3;  // quick: the sanitizer run
  int trials = 0, converged = 0;
  std::vector<double> bias;
  for (int i = 0; i < images; ++i) {
    const ModelInstance truth = test::randomInstance(grey, rng);
    const cv::Mat image = test::renderForTest(grey, truth, 300 + i);
    const std::vector<Eigen::Vector2d> truth_2d = instanceLandmarks(grey, truth);
    const FitResult at_truth = fitter.fit(image, {truth.pose, truth.p, {}});
    bias.push_back(pointRms(at_truth.landmarks, truth_2d));
    for (int j = 0; j < per_image; ++j) {
      const ModelInstance start = test::perturbed(grey, truth, 1.0, rng);
      const FitResult r = fitter.fit(image, {start.pose, start.p, {}});
      ++trials;
      if (pointRms(r.landmarks, at_truth.landmarks) <= 0.5) ++converged;
    }
  }
  std::sort(bias.begin(), bias.end());
  std::printf("%s %s: %d/%d converged; the optimum %.2f px (median) from the truth\n",
              featureName(c.features).c_str(), algorithmName(c.algorithm).c_str(), converged,
              trials, bias[bias.size() / 2]);
  EXPECT_LT(bias[bias.size() / 2], 2.5);
  EXPECT_GE(converged, trials * c.min_converged_percent / 100);
}

// Measured (10 renders x 3 starts; the per-sample default fits these as uniform, the feature
// models holding no residual scales): IGO ESFA 28, SFA 19 (the feature image's own gradient is
// rougher than the appearance's), ENFA 23, ERSFA 28 of 30; dense SIFT (its default 6,000-pixel
// frame, half the fixture's resolution per side, so 0.5 px is a quarter of a frame pixel)
// ESFA 24, SFA 26. (Renders of the band-free grey model built the same way; before the fixture
// had its band, renders of the fixture itself: IGO 27, 16, 28, 30, dense SIFT 18, 28.)
const FeatureCase kFeatureCases[] = {
    {FeatureType::kIgo, Algorithm::kEsfa, 30, 75},   {FeatureType::kIgo, Algorithm::kSfa, 30, 35},
    {FeatureType::kIgo, Algorithm::kEnfa, 30, 75},   {FeatureType::kIgo, Algorithm::kErsfa, 60, 80},
    {FeatureType::kDsift, Algorithm::kEsfa, 30, 45}, {FeatureType::kDsift, Algorithm::kSfa, 30, 75},
};

INSTANTIATE_TEST_SUITE_P(FeatureTypes, FeatureFit, ::testing::ValuesIn(kFeatureCases),
                         [](const ::testing::TestParamInfo<FeatureCase>& info) {
                           return featureName(info.param.features) + "_" +
                                  algorithmName(info.param.algorithm);
                         });

// The first level's restart from nearby starts (Fitter::fitBest) applies to feature models at
// their own share (failedFitShare): on a textured background with no face every fit fails and
// is fitted again 7 times, the grey fixture's and a dense SIFT model's (levels as the builder
// makes them); a dense SIFT fit of a noisy render of a face from its true parameters, whose
// share is above the grey models' kFailedFitShare but below the feature models', is not.
TEST(FeatureFitStarts, AFeatureModelRestartsAboveItsOwnFailedShare) {
  EXPECT_EQ(failedFitShare(FeatureType::kGrey), kFailedFitShare);
  EXPECT_EQ(failedFitShare(FeatureType::kIgo), kFailedFeatureFitShare);
  EXPECT_EQ(failedFitShare(FeatureType::kDsift), kFailedFeatureFitShare);
  const Model& grey = test::fitFixtureModel();
  Model dsift = grey;
  AppearanceOptions options;
  options.features = FeatureType::kDsift;
  options.band = 0;
  addAppearance(dsift, test::fitFixtureTextureSamples(), options);
  ASSERT_GE(levelCount(grey), 2);
  ASSERT_GE(levelCount(dsift), 2);
  Params params;
  params.algorithm = Algorithm::kEsfa;
  params.prior_weight = 0;
  const Fitter grey_fitter(grey, params), dsift_fitter(dsift, params);

  const cv::Mat background =
      makeProceduralBackground(cv::Size(grey.camera.width, grey.camera.height), 11);
  const InitialEstimate at_base{grey.base_pose, Eigen::VectorXd(), {}};
  Fitter::FitChoice g, d;
  grey_fitter.fitBest(background, {at_base}, &g);
  dsift_fitter.fitBest(background, {at_base}, &d);
  std::printf("background: grey share %.2f, %d restarts; dense SIFT %.2f, %d\n", g.shares.at(0),
              g.restarts, d.shares.at(0), d.restarts);
  EXPECT_GT(g.shares.at(0), kFailedFitShare);
  EXPECT_EQ(g.restarts, 7);
  EXPECT_GT(d.shares.at(0), kFailedFeatureFitShare);
  EXPECT_EQ(d.restarts, 7);

  std::mt19937 rng(4);
  const ModelInstance truth = test::randomInstance(grey, rng);
  // Sensor noise of 30 grey levels: the dense SIFT fit explains less of it than of a clean
  // render (measured shares 0.36 clean, 0.59 at this noise, 0.76 at 60), the grey fit 0.17.
  const cv::Mat render = test::renderForTest(grey, truth, 41);
  cv::Mat noise(render.size(), CV_32FC(render.channels()));
  cv::RNG noise_rng(7);
  noise_rng.fill(noise, cv::RNG::NORMAL, 0, 30);
  cv::Mat face;
  render.convertTo(face, CV_32F);
  face = cv::max(cv::min(face + noise, 255), 0);
  Fitter::FitChoice f;
  dsift_fitter.fitBest(face, {{truth.pose, truth.p, {}}}, &f);
  std::printf("noisy face: dense SIFT share %.2f, %d restarts\n", f.shares.at(0), f.restarts);
  EXPECT_GT(f.shares.at(0), kFailedFitShare);
  EXPECT_LE(f.shares.at(0), kFailedFeatureFitShare);
  EXPECT_EQ(f.restarts, 0);
}

}  // namespace
}  // namespace aam25d
