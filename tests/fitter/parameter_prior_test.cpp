// The MAP fit's priors (fitter/internal/parameter_prior.h): the weight's precedence, sigma^2, the normal
// equations' prior terms against a direct solve, and what the prior does to fits of the fixture
// model's own instances.
#include "fitter/internal/parameter_prior.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <random>

#include "common/error.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"

namespace aam25d {
namespace {

Model modelWithAppearance() {
  Model m;
  m.pdm.variances = Eigen::Vector2d(4.0, 0.0);
  m.appearance.mean = Eigen::VectorXd::Zero(10);
  m.appearance.modes = Eigen::MatrixXd::Identity(10, 3);
  m.appearance.variances = Eigen::Vector3d(9, 4, 1);
  m.appearance.variance_kept = 0.7;  // total 20, 6 of it outside the modes
  return m;
}

TEST(ParameterPrior, ResidualVarianceIsTheTextureVarianceOutsideTheModesPerPixel) {
  EXPECT_NEAR(residualVariance(modelWithAppearance()), 6.0 / 10, 1e-12);
  EXPECT_EQ(residualVariance(Model{}), 0.0);
}

TEST(ParameterPrior, WeightComesFromTheParamsThenTheModelThenTheFallback) {
  Model m = modelWithAppearance();
  Params params;
  EXPECT_EQ(priorWeight(m, params), kFallbackPriorWeight);
  m.prior_weight = 250;
  EXPECT_EQ(priorWeight(m, params), 250);
  params.prior_weight = 0;
  EXPECT_EQ(priorWeight(m, params), 0);
}

TEST(ParameterPrior, PrecisionsAreTheWeightedNoiseOverEachVariance) {
  const ParameterPrior prior(modelWithAppearance(), 10);
  ASSERT_TRUE(prior.active());
  EXPECT_NEAR(prior.shapePrecision()[0], 10 * 0.6 / 4.0, 1e-12);
  EXPECT_EQ(prior.shapePrecision()[1], 0.0);  // a mode without variance: flat, not infinite
  ASSERT_EQ(prior.appearancePrecision().size(), 5);
  EXPECT_NEAR(prior.appearancePrecision()[2], 10 * 0.6 / 1.0, 1e-12);
  EXPECT_EQ(prior.appearancePrecision()[3], 0.0);  // gain
  EXPECT_EQ(prior.appearancePrecision()[4], 0.0);  // offset
  EXPECT_FALSE(ParameterPrior(modelWithAppearance(), 0).active());
  EXPECT_THROW(ParameterPrior(modelWithAppearance(), -1), Error);
}

// The Gauss-Newton step with the prior's terms equals the least-squares solution of the
// stacked system [J; D^1/2] d = [e; -+D^1/2 x]: minimising ||J d - e||^2 + (x +- d)^T D (x +- d).
TEST(ParameterPrior, AddGivesTheStepOfTheRegularisedLeastSquares) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  const int rows = 30, unknowns = 5, first = 2, n = 3;
  Eigen::MatrixXd J(rows, unknowns);
  for (int i = 0; i < J.size(); ++i) J.data()[i] = g(rng);
  Eigen::VectorXd e(rows), x(n), D(n);
  for (int i = 0; i < rows; ++i) e[i] = g(rng);
  for (int i = 0; i < n; ++i) {
    x[i] = g(rng);
    D[i] = 0.5 + i;
  }
  for (bool additive : {true, false}) {
    Eigen::MatrixXd H = J.transpose() * J;
    Eigen::VectorXd b = J.transpose() * e;
    ParameterPrior::add(D, x, first, additive, &H, &b);
    const Eigen::VectorXd step = H.ldlt().solve(b);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows + n, unknowns);
    Eigen::VectorXd y(rows + n);
    A.topRows(rows) = J;
    y.head(rows) = e;
    const double sign = additive ? 1 : -1;  // the parameters after the step: x + sign d
    for (int i = 0; i < n; ++i) {
      A(rows + i, first + i) = sign * std::sqrt(D[i]);
      y[rows + i] = -std::sqrt(D[i]) * x[i];
    }
    const Eigen::VectorXd direct = A.colPivHouseholderQr().solve(y);
    EXPECT_LT((step - direct).norm(), 1e-10) << (additive ? "additive" : "compositional");
  }
}

// On renders of the model's own instances the data term dominates: started at the truth, a
// fit with the model's own prior (chosen by aam25d-build) ends at most 0.1 px farther from the
// truth than the maximum-likelihood fit. (The two may differ by more than that: both end
// 0.2-0.4 px from the truth, within the noise of the render.)
TEST(ParameterPrior, BarelyMovesConvergedFitsOfTheModelsOwnInstances) {
  const Model& model = test::fitFixtureModel();
  ASSERT_TRUE(model.prior_weight.has_value());  // aam25d-build chose one
  EXPECT_GT(*model.prior_weight, 0);
  Params ml;
  ml.prior_weight = 0;
  const Fitter ml_fitter(model, ml);
  const Fitter map_fitter(model, Params{});
  std::mt19937 rng(21);
  for (int i = 0; i < 6; ++i) {
    const ModelInstance truth = test::randomInstance(model, rng);
    const cv::Mat image = test::renderForTest(model, truth, 700 + i);
    const std::vector<Eigen::Vector2d> truth_2d = instanceLandmarks(model, truth);
    const InitialEstimate at_truth{truth.pose, truth.p, truth.lambda};
    const double ml_error = pointRms(ml_fitter.fit(image, at_truth).landmarks, truth_2d);
    const double map_error = pointRms(map_fitter.fit(image, at_truth).landmarks, truth_2d);
    EXPECT_LT(ml_error, 1.0) << "render " << i;
    EXPECT_LT(map_error, ml_error + 0.1) << "render " << i;
  }
}

// Weight 0 takes none of the prior's paths: the fit equals that of a model whose residual
// variance is zero (where any weight gives an inactive prior), and differs from a weighted one.
TEST(ParameterPrior, WeightZeroIsTheMaximumLikelihoodFit) {
  const Model& model = test::fitFixtureModel();
  Model no_noise = model;
  no_noise.appearance.variance_kept = 1.0;
  for (CoarseLevel& l : no_noise.coarse_levels) l.appearance.variance_kept = 1.0;
  std::mt19937 rng(5);
  const ModelInstance truth = test::randomInstance(model, rng);
  const cv::Mat image = test::renderForTest(model, truth, 77);
  const ModelInstance start = test::perturbed(model, truth, 1.0, rng);
  const InitialEstimate from{start.pose, start.p, start.lambda};
  for (Algorithm a : {Algorithm::kEsfa, Algorithm::kNfa, Algorithm::kErnfa}) {
    Params zero, heavy;
    zero.algorithm = heavy.algorithm = a;
    zero.prior_weight = 0;
    heavy.prior_weight = 1e6;
    const FitResult r0 = Fitter(model, zero).fit(image, from);
    const FitResult r1 = Fitter(no_noise, heavy).fit(image, from);
    EXPECT_EQ(r0.landmarks, r1.landmarks) << algorithmName(a);
    EXPECT_EQ(r0.lambda, r1.lambda) << algorithmName(a);
    const FitResult r2 = Fitter(model, heavy).fit(image, from);
    EXPECT_NE(r0.p, r2.p) << algorithmName(a);
  }
}

TEST(ParameterPrior, FitterRefusesANegativeWeight) {
  Params params;
  params.prior_weight = -0.5;
  EXPECT_THROW(Fitter(test::fitFixtureModel(), params), Error);
}

}  // namespace
}  // namespace aam25d
