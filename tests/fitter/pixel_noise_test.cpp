// Per-sample noise (PixelNoise::kPerSample, fitter/internal/fit_model.h): the fit model whitens every
// texture by s_i ~ 1 / sigma_i from the model's training-fit residual scales. The whitened
// model must describe the same textures with the same prior, the gradients must be the scaled
// gradients of the unwhitened textures, and a fit must then discount what the model says
// varies.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>

#include "common/warp.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/fitter_internals.h"
#include "test_data.h"

namespace aam25d {
namespace {

// The fixture's model holds per-sample scales from its training fits.
TEST(PixelNoise, WhitenedModelDescribesTheSameTexturesWithTheSamePrior) {
  const Model& model = test::fitFixtureModel();
  ASSERT_EQ(model.appearance.robust_scale.size(), model.appearance.mean.size());
  const FitModel uniform(model, PixelNoise::kUniform), whitened(model, PixelNoise::kPerSample);
  EXPECT_FALSE(uniform.whitened());
  ASSERT_TRUE(whitened.whitened());
  const Eigen::VectorXf& s = whitened.sampleScale();
  EXPECT_NEAR(s.cast<double>().squaredNorm() / s.size(), 1.0, 1e-4);  // weights of mean one
  EXPECT_GT(s.maxCoeff() / s.minCoeff(), 1.5);  // the scales do differ between samples
  const int M = whitened.appearanceCount(), m = model.appearance.modeCount();
  const Eigen::MatrixXd gram = (whitened.basis().transpose() * whitened.basis()).cast<double>();
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(M, M)).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_EQ((whitened.appearanceVariances().array() == 0).count(), 2);  // gain, offset: flat
  EXPECT_LT((whitened.madScale() - s.cwiseProduct(uniform.madScale())).cwiseAbs().maxCoeff(),
            1e-3f);

  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 1);
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::VectorXd lambda(M);
    for (int i = 0; i < M; ++i)
      lambda[i] = g(rng) * (i < m ? std::sqrt(model.appearance.variances[i]) : 20.0);
    EXPECT_EQ(uniform.lambdaFromModel(lambda), lambda);
    const Eigen::VectorXd fit_lambda = whitened.lambdaFromModel(lambda);
    EXPECT_LT((whitened.lambdaToModel(fit_lambda) - lambda).norm(), 1e-9 * lambda.norm());
    // The same texture, whitened.
    const Eigen::VectorXf raw = uniform.mean() + uniform.basis() * lambda.cast<float>();
    const Eigen::VectorXf white = whitened.mean() + whitened.basis() * fit_lambda.cast<float>();
    EXPECT_LT((white - s.cwiseProduct(raw)).norm(), 1e-4 * white.norm());
    // The same prior: sum over the modes of lambda^2 / variance.
    double model_prior = 0, fit_prior = 0;
    for (int i = 0; i < m; ++i)
      model_prior += lambda[i] * lambda[i] / model.appearance.variances[i];
    for (int k = 0; k < M; ++k)
      if (whitened.appearanceVariances()[k] > 0)
        fit_prior += fit_lambda[k] * fit_lambda[k] / whitened.appearanceVariances()[k];
    EXPECT_NEAR(fit_prior, model_prior, 1e-6 * model_prior);
  }
}

// The gradient of a whitened texture is s_i times the gradient of the texture itself (of a
// ramp: s_i times its slope).
TEST(PixelNoise, GradientOfAWhitenedTextureIsTheScaledGradient) {
  const Model& model = test::fitFixtureModel();
  const FitModel uniform(model, PixelNoise::kUniform), whitened(model, PixelNoise::kPerSample);
  const TextureFrame& f = whitened.frame();
  Eigen::VectorXf ramp(f.pixelCount());
  for (int i = 0; i < f.pixelCount(); ++i) ramp[i] = 2.f * f.pixels[i].x() - 3.f * f.pixels[i].y();
  const Eigen::Matrix2Xf expected = uniform.gradient()(ramp);
  Eigen::VectorXf white = ramp;
  whitened.whiten(&white);
  const Eigen::Matrix2Xf g = whitened.gradient()(white);
  const Eigen::VectorXf& s = whitened.sampleScale();
  ASSERT_EQ(g.cols(), expected.cols());
  for (int i = 0; i < f.pixelCount(); ++i) {
    EXPECT_NEAR(g(0, i), s[i] * expected(0, i), 1e-3 * (1 + std::abs(expected(0, i))));
    EXPECT_NEAR(g(1, i), s[i] * expected(1, i), 1e-3 * (1 + std::abs(expected(1, i))));
  }
}

// A model without scales has nothing to weigh by: per-sample is then the uniform fit, bit for
// bit.
TEST(PixelNoise, ModelWithoutScalesFitsAsUniform) {
  Model bare = test::fitFixtureModel();
  bare.appearance.robust_scale.resize(0);
  for (CoarseLevel& level : bare.coarse_levels) level.appearance.robust_scale.resize(0);
  Params uniform_params, per_sample_params;
  uniform_params.pixel_noise = PixelNoise::kUniform;
  per_sample_params.pixel_noise = PixelNoise::kPerSample;
  const Fitter uniform(bare, uniform_params), per_sample(bare, per_sample_params);
  EXPECT_FALSE(FitterInternals::fitModel(per_sample)->whitened());
  std::mt19937 rng(11);
  const ModelInstance truth = test::randomInstance(bare, rng);
  const cv::Mat image = test::renderForTest(bare, truth, 5);
  const ModelInstance start = test::perturbed(bare, truth, 1.0, rng);
  const FitResult a = uniform.fit(image, {start.pose, start.p, {}});
  const FitResult b = per_sample.fit(image, {start.pose, start.p, {}});
  ASSERT_EQ(a.landmarks.size(), b.landmarks.size());
  for (size_t k = 0; k < a.landmarks.size(); ++k) EXPECT_EQ(a.landmarks[k], b.landmarks[k]);
  EXPECT_EQ(a.lambda, b.lambda);
}

// Where the model says a region's samples vary (scales x8 over the frame's left third), an
// image that shows something else there (random blobs over the face's left third) pulls the
// uniform fit off and much less the per-sample one. ESFA from the paper's k = 1 starts, no
// prior. Measured: within 1 px uniform 0/18 (mean 4.18 px), per-sample 8/18 (0.99 px); quick
// mode 0/9 and 5/9.
TEST(PixelNoise, DiscountsARegionTheModelSaysVaries) {
  Model model = test::fitFixtureModel();
  const TextureFrame frame = textureFrameOf(model);
  std::vector<int> region;
  for (int i = 0; i < frame.pixelCount(); ++i)
    if (frame.pixels[i].x() < frame.width / 3) region.push_back(i);
  ASSERT_GT(region.size(), frame.pixels.size() / 5);
  for (int i : region) model.appearance.robust_scale[i] *= 8;
  Params params;
  params.prior_weight = 0;
  params.coarse_to_fine = false;
  params.pixel_noise = PixelNoise::kUniform;
  const Fitter uniform(model, params);
  params.pixel_noise = PixelNoise::kPerSample;
  const Fitter per_sample(model, params);

  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(0, 1);
  const int images = test::quickMode() ? 3 : 6, per_image = 3;
  int trials = 0, uniform_close = 0, per_sample_close = 0;
  double uniform_sum = 0, per_sample_sum = 0;
  for (int i = 0; i < images; ++i) {
    const ModelInstance truth = test::randomInstance(model, rng);
    cv::Mat image = test::renderForTest(model, truth, 300 + i);
    // The region's footprint in the image, painted over with bright and dark blobs.
    const Eigen::Matrix2Xd at = warpPositions(frame, projectedMesh(model, truth.p, truth.pose));
    cv::Mat mask = cv::Mat::zeros(image.size(), CV_8U);
    for (int k : region) {
      const cv::Point q(static_cast<int>(at(0, k)), static_cast<int>(at(1, k)));
      if (q.inside(cv::Rect(0, 0, image.cols, image.rows))) mask.at<uchar>(q) = 255;
    }
    cv::dilate(mask, mask, cv::Mat(), cv::Point(-1, -1), 2);
    cv::Mat blobs(image.size(), image.type(), cv::Scalar::all(128));
    for (int b = 0; b < 40; ++b) {
      const cv::Point c(static_cast<int>(u(rng) * image.cols),
                        static_cast<int>(u(rng) * image.rows));
      cv::circle(blobs, c, 3 + static_cast<int>(u(rng) * 12),
                 cv::Scalar::all(u(rng) < 0.5 ? 20 : 235), cv::FILLED);
    }
    blobs.copyTo(image, mask);
    const std::vector<Eigen::Vector2d> truth_2d = instanceLandmarks(model, truth);
    for (int j = 0; j < per_image; ++j) {
      const ModelInstance start = test::perturbed(model, truth, 1.0, rng);
      const double e_uniform =
          pointRms(uniform.fit(image, {start.pose, start.p, {}}).landmarks, truth_2d);
      const double e_per_sample =
          pointRms(per_sample.fit(image, {start.pose, start.p, {}}).landmarks, truth_2d);
      ++trials;
      uniform_close += e_uniform <= 1.0;
      per_sample_close += e_per_sample <= 1.0;
      uniform_sum += e_uniform;
      per_sample_sum += e_per_sample;
    }
  }
  std::printf("occluded third: within 1 px uniform %d/%d (mean %.2f px), per-sample %d/%d (%.2f)\n",
              uniform_close, trials, uniform_sum / trials, per_sample_close, trials,
              per_sample_sum / trials);
  EXPECT_GE(per_sample_close, uniform_close + trials / 5);
  EXPECT_LT(per_sample_sum, 0.7 * uniform_sum);
}

}  // namespace
}  // namespace aam25d
