// The block products of the shared Gauss-Newton core equal the paper's per-pixel sums over the
// steepest-descent images (eqs. 14, 17, 21, 24, 34), built here the slow, literal way: for grey
// models and for feature models of 2 and 8 channels (one steepest-descent row per pixel and
// channel, common/features.h).
#include "fitter/internal/normal_equations.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "common/warp_jacobian.h"
#include "fit_fixture.h"
#include "fitter/internal/fit_model.h"

namespace aam25d {
namespace {

class NormalEquations : public ::testing::TestWithParam<FeatureType> {
 protected:
  void SetUp() override {
    const Model& grey = test::fitFixtureModel();
    fm_ = std::make_unique<FitModel>(
        GetParam() == FeatureType::kGrey ? grey : test::withFeatureLayout(grey, GetParam()));
    std::mt19937 rng(3);
    std::normal_distribution<float> g(0, 1);
    const int N = fm_->sampleCount();
    ASSERT_EQ(N, fm_->pixelCount() * featureChannels(GetParam()));
    gradient_.resize(2, N);
    error_.resize(N);
    weights_.resize(N);
    for (int i = 0; i < N; ++i) {
      gradient_(0, i) = g(rng) * 10;
      gradient_(1, i) = g(rng) * 10;
      error_[i] = g(rng) * 5;
      weights_[i] = (i % 7 == 0) ? 0.f : 1.f;
      if (weights_[i] == 0.f) outliers_.push_back(i);
    }
    Eigen::VectorXd p = Eigen::VectorXd::Zero(fm_->shapeCount());
    p[0] = 0.7 * std::sqrt(fm_->model().pdm.variances[0]);
    const VertexJacobians vj = posedVertexJacobians(fm_->model(), p, RigidTransform{});
    V_.resize(vj.dp.rows(), vj.dp.cols() + 6);
    V_ << vj.dp, vj.dq;
    // The literal SD images: grad(x) . dW/d(p, q)(x), one row per pixel.
    const WarpJacobians J = warpJacobians(fm_->frame(), vj);
    SD_.resize(N, V_.cols());
    for (int s = 0; s < N; ++s) {
      const int i = s % fm_->pixelCount();  // the sample's pixel moves its every channel
      Eigen::MatrixXd Ji(2, V_.cols());
      Ji << J.dp.middleRows(2 * i, 2), J.dq.middleRows(2 * i, 2);
      SD_.row(s) = gradient_.col(s).cast<double>().transpose() * Ji;
    }
  }
  std::unique_ptr<FitModel> fm_;
  Eigen::Matrix2Xf gradient_;
  Eigen::VectorXf error_, weights_;
  std::vector<int> outliers_;
  Eigen::MatrixXd V_, SD_;
};

TEST_P(NormalEquations, WeightedHessianAndGradientMatchPerPixelSums) {
  const VertexTerms t = vertexTerms(fm_->frame(), fm_->pixelRuns(), gradient_, error_, &weights_, 2);
  const Eigen::MatrixXd H = V_.transpose() * t.BtWB * V_;
  const Eigen::VectorXd b = V_.transpose() * t.BtWE;
  const Eigen::VectorXd w = weights_.cast<double>();
  const Eigen::MatrixXd H_ref = SD_.transpose() * w.asDiagonal() * SD_;
  const Eigen::VectorXd b_ref = SD_.transpose() * w.cwiseProduct(error_.cast<double>());
  EXPECT_LT((H - H_ref).norm() / H_ref.norm(), 1e-5);
  EXPECT_LT((b - b_ref).norm() / b_ref.norm(), 1e-5);
}

TEST_P(NormalEquations, CouplingAndGramMatchPerPixelSums) {
  const Eigen::MatrixXd A = fm_->basis().cast<double>();
  const Eigen::MatrixXd BtA =
      gradientBasisCoupling(fm_->frame(), gradient_, fm_->basis(), nullptr, 2) -
      gradientBasisCoupling(fm_->frame(), gradient_, fm_->basis(), &outliers_, 1);
  const Eigen::VectorXd w = weights_.cast<double>();
  const Eigen::MatrixXd ref = SD_.transpose() * w.asDiagonal() * A;  // (BV)^T W A
  EXPECT_LT((V_.transpose() * BtA - ref).norm() / ref.norm(), 1e-5);
  const Eigen::MatrixXd gram = weightedBasisGram(fm_->basis(), outliers_);
  const Eigen::MatrixXd gram_ref = A.transpose() * w.asDiagonal() * A;
  EXPECT_LT((gram - gram_ref).norm(), 1e-4);
  const Eigen::VectorXd proj = basisProject(fm_->basis(), error_, &weights_, 2);
  const Eigen::VectorXd proj_ref = A.transpose() * w.cwiseProduct(error_.cast<double>());
  EXPECT_LT((proj - proj_ref).norm() / proj_ref.norm(), 1e-5);
}

// ESFA's precomputed triangle coupling, contracted with lambda and mapped by per-triangle
// Jacobians, equals the coupling computed from the mapped gradient of the appearance instance
// (eq. 28 is linear in lambda).
TEST_P(NormalEquations, EfficientCouplingIsLinearInLambda) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  const int M = fm_->appearanceCount();
  Eigen::VectorXd lambda(M);
  for (int i = 0; i < lambda.size(); ++i) lambda[i] = 300 * g(rng);
  std::vector<Eigen::Matrix2f> J(fm_->frame().triangles.size());
  for (auto& j : J) j = Eigen::Matrix2f::Random() + 2 * Eigen::Matrix2f::Identity();
  const Eigen::Matrix2Xf grad =
      imageGradient(fm_->frame(), fm_->gradient()(appearanceInstance(*fm_, lambda, 1)), J);
  const Eigen::MatrixXd direct =
      gradientBasisCoupling(fm_->frame(), grad, fm_->basis(), nullptr, 1);
  Eigen::VectorXf ext(M + 1);
  ext << 1.f, lambda.cast<float>();
  const Eigen::MatrixXd contracted =
      couplingFromTriangles(fm_->frame(), fm_->triangleCoupling() * ext, J, M);
  EXPECT_LT((contracted - direct).norm() / direct.norm(), 1e-4);
}

TEST_P(NormalEquations, VertexCouplingEqualsTriangleCouplingForOneJacobian) {
  const int M = fm_->appearanceCount();
  Eigen::VectorXf ext = Eigen::VectorXf::LinSpaced(M + 1, -2.f, 3.f);
  ext[0] = 1.f;
  Eigen::Matrix2f J;
  J << 0.8f, -0.3f, 0.4f, 1.1f;
  const std::vector<Eigen::Matrix2f> all(fm_->frame().triangles.size(), J);
  const Eigen::MatrixXd by_triangle =
      couplingFromTriangles(fm_->frame(), fm_->triangleCoupling() * ext, all, M);
  const Eigen::MatrixXd by_vertex =
      couplingFromVertices(fm_->vertexCoupling() * ext, J, fm_->vertexCount(), M);
  EXPECT_LT((by_vertex - by_triangle).norm() / by_triangle.norm(), 1e-5);
}

// At the base pose the warp is the frame scale: the per-triangle Jacobians are scale * I.
TEST_P(NormalEquations, FrameFromImageJacobiansAtTheBasePose) {
  const Model& m = fm_->model();
  const std::vector<Eigen::Vector2d> image =
      projectedInstance(m, Eigen::VectorXd(), Eigen::VectorXd(), Eigen::VectorXd());
  const std::vector<Eigen::Matrix2f> J = frameFromImageJacobians(fm_->frame(), image, 1e9);
  for (const Eigen::Matrix2f& j : J)
    EXPECT_LT((j - float(m.base_mesh.scale) * Eigen::Matrix2f::Identity()).norm(),
              0.05 * m.base_mesh.scale);
}

TEST_P(NormalEquations, FusedAppearanceAndProjectionMatchTheSeparateProducts) {
  Eigen::VectorXd lambda = Eigen::VectorXd::LinSpaced(fm_->appearanceCount(), -400, 300);
  Eigen::VectorXf fused_appearance;
  const Eigen::VectorXd fused = appearanceAndProjection(*fm_, lambda, error_, 2, &fused_appearance);
  const Eigen::VectorXf appearance = appearanceInstance(*fm_, lambda, 1);
  const Eigen::VectorXd projection = basisProject(fm_->basis(), error_, nullptr, 1);
  EXPECT_LT((fused_appearance - appearance).norm() / appearance.norm(), 1e-6);
  EXPECT_LT((fused - projection).norm() / projection.norm(), 1e-5);
}

// The frame gradient of a linear ramp is the ramp's slope in frame pixels, channel by channel
// (channel c a ramp of slope (2 + c, c - 3)); for a model weighing its samples (the grey
// fixture's residual scales) of the whitened ramp, s .* the slope.
TEST_P(NormalEquations, FrameGradientOfARamp) {
  const TextureFrame& f = fm_->frame();
  const int n = f.pixelCount(), C = fm_->channelCount();
  Eigen::VectorXf ramp(C * n);
  for (int c = 0; c < C; ++c)
    for (int i = 0; i < n; ++i)
      ramp[c * n + i] = (2.f + c) * f.pixels[i].x() + (c - 3.f) * f.pixels[i].y();
  fm_->whiten(&ramp);
  const Eigen::Matrix2Xf g = fm_->gradient()(ramp);
  ASSERT_EQ(g.cols(), C * n);
  int checked = 0;
  for (int i = 0; i < n; ++i) {
    if (f.indexAt(f.pixels[i].x() - 1, f.pixels[i].y()) < 0 ||
        f.indexAt(f.pixels[i].x(), f.pixels[i].y() + 1) < 0)
      continue;
    for (int c = 0; c < C; ++c) {
      const float s = fm_->whitened() ? fm_->sampleScale()[c * n + i] : 1.f;
      EXPECT_NEAR(g(0, c * n + i), s * (2 + c), 1e-4 * std::max(1.f, s));
      EXPECT_NEAR(g(1, c * n + i), s * (c - 3), 1e-4 * std::max(1.f, s));
    }
    ++checked;
  }
  EXPECT_GT(checked, n / 2);
}

INSTANTIATE_TEST_SUITE_P(FeatureTypes, NormalEquations,
                         ::testing::Values(FeatureType::kGrey, FeatureType::kIgo,
                                           FeatureType::kDsift),
                         [](const ::testing::TestParamInfo<FeatureType>& info) {
                           return featureName(info.param);
                         });

}  // namespace
}  // namespace aam25d
