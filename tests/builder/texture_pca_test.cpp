#include "builder/texture_pca.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "common/error.h"
#include "common/thin_svd.h"
#include "subspace_fixture.h"

namespace aam25d {
namespace {

using test::subspaceSine;

Eigen::MatrixXd randomOrthonormal(int rows, int cols, std::mt19937* rng) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::MatrixXd a = Eigen::MatrixXd::NullaryExpr(rows, cols, [&] { return n(*rng); });
  return Eigen::HouseholderQR<Eigen::MatrixXd>(a).householderQ() *
         Eigen::MatrixXd::Identity(rows, cols);
}

// Textures mean + basis * c + noise whose coefficients have exactly the sample variances
// `variances` and are uncorrelated (so a noise-free PCA would recover them exactly).
struct Synthetic {
  Eigen::VectorXd mean;
  Eigen::MatrixXd basis;
  Eigen::VectorXd variances;
  Eigen::MatrixXf textures;
};

Synthetic makeSynthetic(int pixels, int n, const Eigen::VectorXd& variances, double noise,
                        unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Synthetic s;
  s.variances = variances;
  s.basis = randomOrthonormal(pixels, static_cast<int>(variances.size()), &rng);
  s.mean = Eigen::VectorXd::NullaryExpr(pixels, [&] { return 128 + 30 * g(rng); });
  // Centred, orthonormalised coefficient rows: row k has sum of squares (N - 1) variances[k].
  Eigen::MatrixXd c = Eigen::MatrixXd::NullaryExpr(n, variances.size(), [&] { return g(rng); });
  c.rowwise() -= c.colwise().mean();
  c = Eigen::HouseholderQR<Eigen::MatrixXd>(c).householderQ() *
      Eigen::MatrixXd::Identity(n, variances.size());
  for (Eigen::Index k = 0; k < variances.size(); ++k) c.col(k) *= std::sqrt((n - 1) * variances[k]);
  const Eigen::MatrixXd x = (s.basis * c.transpose()).colwise() + s.mean;
  s.textures =
      (x + Eigen::MatrixXd::NullaryExpr(pixels, n, [&] { return noise * g(rng); })).cast<float>();
  return s;
}

void fixSigns(Eigen::MatrixXd* modes) {
  for (Eigen::Index k = 0; k < modes->cols(); ++k) {
    Eigen::Index at;
    modes->col(k).cwiseAbs().maxCoeff(&at);
    if ((*modes)(at, k) < 0) modes->col(k) *= -1;
  }
}

TEST(TexturePca, RecoversKnownModesAndVariances) {
  const Eigen::Vector3d variances(400, 100, 25);
  // Noise sigma tilts a mode of variance v by about sqrt(pixels / N) sigma / sqrt(v) = 0.006 here.
  const Synthetic s = makeSynthetic(600, 300, variances, 0.02, 1);
  MatrixTextureSource source(s.textures);
  TexturePcaOptions options;
  options.variance_fraction = 0.999;
  options.max_modes = 3;
  options.block_size = 64;
  const AppearanceModel model = textureModel(source, options);
  ASSERT_EQ(model.modeCount(), 3);
  EXPECT_EQ(model.training_textures, 300);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(model.variances[k] / variances[k], 1.0, 0.02) << k;
  EXPECT_LT(subspaceSine(model.modes, s.basis), 0.01);
  EXPECT_LT((model.mean - s.mean).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_GT(model.variance_kept, 0.99);
  EXPECT_LE(model.variance_kept, 1.0);
}

TEST(TexturePca, MatchesDirectSvdOfTheDataMatrix) {
  const Synthetic s = makeSynthetic(50, 20, Eigen::Vector3d(400, 100, 25), 2.0, 2);
  const Eigen::MatrixXd x = s.textures.cast<double>();
  const Eigen::VectorXd mean = x.rowwise().mean();
  const Eigen::MatrixXd centred = x.colwise() - mean;
  const ThinSvd svd = thinSvd(centred);
  const Eigen::VectorXd variances = svd.singular_values.array().square() / 19.0;
  Eigen::MatrixXd u = svd.u.leftCols(19);  // rank N - 1 after centring
  fixSigns(&u);

  TexturePcaOptions options;
  options.variance_fraction = 1.0;
  std::map<int, AppearanceModel> models;
  for (int block : {1, 7, 1000}) {
    options.block_size = block;
    MatrixTextureSource source(s.textures);
    models[block] = textureModel(source, options);
    const AppearanceModel& model = models[block];
    ASSERT_EQ(model.modeCount(), 19) << "block " << block;
    EXPECT_LT((model.mean - mean).norm(), 1e-9 * mean.norm());
    for (int k = 0; k < 19; ++k)
      EXPECT_NEAR(model.variances[k], variances[k], 1e-6 * variances[k]) << k;
    EXPECT_LT((model.modes - u).cwiseAbs().maxCoeff(), 1e-6) << "block " << block;
    EXPECT_NEAR(model.variance_kept, 1.0, 1e-9);
  }
  for (int block : {7, 1000}) {
    EXPECT_LT((models[block].modes - models[1].modes).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((models[block].variances - models[1].variances).norm(),
              1e-9 * models[1].variances.norm());
    EXPECT_LT((models[block].gain_offset - models[1].gain_offset).cwiseAbs().maxCoeff(), 1e-9);
  }
}

void expectOrthonormalAndSpanning(const Eigen::MatrixXd& modes, const Eigen::MatrixXd& gain_offset,
                                  const Eigen::VectorXd& mean) {
  ASSERT_EQ(gain_offset.rows(), mean.size());
  ASSERT_EQ(gain_offset.cols(), 2);
  Eigen::MatrixXd a(mean.size(), modes.cols() + 2);
  a << modes, gain_offset;
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(a.cols(), a.cols());
  EXPECT_LT((a.transpose() * a - identity).cwiseAbs().maxCoeff(), 1e-6);
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(mean.size());
  EXPECT_LT((mean - a * (a.transpose() * mean)).norm(), 1e-6 * mean.norm());
  EXPECT_LT((ones - a * (a.transpose() * ones)).norm(), 1e-6 * ones.norm());
}

TEST(TexturePca, GainOffsetImagesAreOrthonormalAndSpanMeanAndConstant) {
  const Synthetic s = makeSynthetic(400, 80, Eigen::Vector3d(900, 300, 50), 1.0, 3);
  MatrixTextureSource source(s.textures);
  const AppearanceModel model = textureModel(source);
  ASSERT_GT(model.modeCount(), 0);
  expectOrthonormalAndSpanning(model.modes, model.gain_offset, model.mean);

  // The free function on its own, with and without modes.
  std::mt19937 rng(5);
  const Eigen::MatrixXd q = randomOrthonormal(300, 10, &rng);
  const Eigen::VectorXd mean = (Eigen::VectorXd::Random(300).array() * 40 + 120).matrix();
  expectOrthonormalAndSpanning(q, orthonormalGainOffset(q, mean), mean);
  const Eigen::MatrixXd none(300, 0);
  expectOrthonormalAndSpanning(none, orthonormalGainOffset(none, mean), mean);
  // A constant mean leaves no separate offset image.
  EXPECT_THROW(orthonormalGainOffset(q, Eigen::VectorXd::Constant(300, 7.0)), Error);
  EXPECT_THROW(orthonormalGainOffset(q, Eigen::VectorXd::Ones(299)), Error);
}

TEST(TexturePca, RespectsVarianceFractionAndMaxModes) {
  // Variances 400, 100, 25 and noise: 400 / 525 < 0.8, (400 + 100) / 525 > 0.9.
  const Synthetic s = makeSynthetic(200, 60, Eigen::Vector3d(400, 100, 25), 0.2, 4);
  MatrixTextureSource source(s.textures);
  TexturePcaOptions options;
  for (double fraction : {0.5, 0.8, 0.9, 0.97, 0.999}) {
    options.variance_fraction = fraction;
    const AppearanceModel model = textureModel(source, options);
    ASSERT_GT(model.modeCount(), 0);
    EXPECT_GE(model.variance_kept, fraction - 1e-12) << fraction;
    const double total = model.variances.sum() / model.variance_kept;
    const double without_last = model.variances.sum() - model.variances.tail(1)(0);
    EXPECT_LT(without_last / total, fraction) << fraction;  // the fewest modes
    expectOrthonormalAndSpanning(model.modes, model.gain_offset, model.mean);
  }
  options.variance_fraction = 0.5;
  EXPECT_EQ(textureModel(source, options).modeCount(), 1);
  options.variance_fraction = 0.9;
  EXPECT_EQ(textureModel(source, options).modeCount(), 2);
  options.variance_fraction = 1.0;
  options.max_modes = 2;
  AppearanceModel two = textureModel(source, options);
  EXPECT_EQ(two.modeCount(), 2);
  EXPECT_LT(two.variance_kept, 0.99);
  options.max_modes = 0;
  const AppearanceModel zero = textureModel(source, options);
  EXPECT_EQ(zero.modeCount(), 0);
  EXPECT_EQ(zero.modes.rows(), 200);
  EXPECT_DOUBLE_EQ(zero.variance_kept, 0.0);
  expectOrthonormalAndSpanning(zero.modes, zero.gain_offset, zero.mean);
}

TEST(TexturePca, ReportsProgressForEveryStage) {
  const Synthetic s = makeSynthetic(100, 30, Eigen::Vector3d(400, 100, 25), 0.5, 6);
  MatrixTextureSource source(s.textures);
  TexturePcaOptions options;
  options.block_size = 8;
  std::map<std::string, std::pair<int, int>> last;
  options.progress = [&](const std::string& stage, int done, int total) {
    last[stage] = {done, total};
  };
  textureModel(source, options);
  ASSERT_EQ(last.size(), 4u);
  for (const auto& [stage, p] : last) EXPECT_EQ(p.first, p.second) << stage;
  EXPECT_EQ(last["texture Gram matrix"].second, 4 * 5 / 2);
}

class WrongSizeSource : public TextureSource {
 public:
  int count() const override { return 5; }
  int pixels() const override { return 10; }
  void texture(int i, Eigen::VectorXf* out) override {
    *out = Eigen::VectorXf::Constant(i == 3 ? 9 : 10, float(i));
  }
};

TEST(TexturePca, RefusesBadInput) {
  EXPECT_THROW(
      {
        MatrixTextureSource one(Eigen::MatrixXf::Random(20, 1));
        textureModel(one);
      },
      Error);
  EXPECT_THROW(
      {
        MatrixTextureSource none(Eigen::MatrixXf(0, 5));
        textureModel(none);
      },
      Error);
  Eigen::MatrixXf textures = Eigen::MatrixXf::Random(20, 6);
  textures(4, 2) = std::numeric_limits<float>::quiet_NaN();
  MatrixTextureSource nan(textures);
  try {
    textureModel(nan);
    ADD_FAILURE() << "a NaN texture was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("texture 2"), std::string::npos) << e.what();
  }
  textures(4, 2) = std::numeric_limits<float>::infinity();
  MatrixTextureSource inf(textures);
  EXPECT_THROW(textureModel(inf), Error);
  WrongSizeSource wrong;
  EXPECT_THROW(textureModel(wrong), Error);

  MatrixTextureSource good(Eigen::MatrixXf::Random(20, 6));
  TexturePcaOptions options;
  options.variance_fraction = 0;
  EXPECT_THROW(textureModel(good, options), Error);
  options = {};
  options.max_modes = -2;
  EXPECT_THROW(textureModel(good, options), Error);
  options = {};
  options.block_size = 0;
  EXPECT_THROW(textureModel(good, options), Error);
}

// A spectrum that decays slowly: variance 100 / (k + 1) on `modes` directions, plus noise.
Synthetic slowSpectrum(int pixels, int n, int modes, unsigned seed) {
  Eigen::VectorXd v(modes);
  for (int k = 0; k < modes; ++k) v[k] = 100.0 / (k + 1);
  return makeSynthetic(pixels, n, v, 0.05, seed);
}

// The exact PCA of `s` under `options` (their method aside): what a randomised model is held to.
AppearanceModel gramModelOf(const Synthetic& s, TexturePcaOptions options) {
  options.method = TexturePcaMethod::kGram;
  MatrixTextureSource source(s.textures);
  return textureModel(source, options);
}

TEST(RandomizedTexturePca, EqualsTheGramPcaWhenTheSketchSpansEveryTexture) {
  const Synthetic s = slowSpectrum(400, 60, 40, 11);
  TexturePcaOptions options;
  options.variance_fraction = 0.99;
  options.block_size = 16;
  const AppearanceModel gram = gramModelOf(s, options);
  MatrixTextureSource b(s.textures);
  options.method = TexturePcaMethod::kRandomized;
  options.sketch_width = 60;  // = N
  TexturePcaReport report;
  const AppearanceModel randomized = textureModel(b, options, &report);
  EXPECT_EQ(report.method, TexturePcaMethod::kRandomized);
  EXPECT_EQ(report.sketch_width, 60);
  ASSERT_EQ(randomized.modeCount(), gram.modeCount());
  EXPECT_LT(subspaceSine(gram.modes, randomized.modes), 1e-6);
  for (int k = 0; k < gram.modeCount(); ++k)
    EXPECT_NEAR(randomized.variances[k], gram.variances[k], 1e-8 * gram.variances[k]) << k;
  EXPECT_NEAR(randomized.variance_kept, gram.variance_kept, 1e-10);
  EXPECT_LT(report.unexplained_bound, 1e-10);
  EXPECT_LT((randomized.gain_offset - gram.gain_offset).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(RandomizedTexturePca, ItsMeasuredBoundHoldsAgainstTheExactPca) {
  // 600 textures, a sketch of 40 for 30 modes: the sketch misses part of the tail.
  const Synthetic s = slowSpectrum(500, 600, 200, 12);
  TexturePcaOptions options;
  options.max_modes = 30;
  options.block_size = 64;
  const AppearanceModel gram = gramModelOf(s, options);
  MatrixTextureSource b(s.textures);
  std::map<int, double> deficit;  // the exact modes' variance share over the randomised ones'
  for (int q : {0, 2}) {
    options.method = TexturePcaMethod::kRandomized;
    options.power_iterations = q;
    TexturePcaReport report;
    const AppearanceModel randomized = textureModel(b, options, &report);
    ASSERT_EQ(randomized.modeCount(), 30);
    EXPECT_EQ(report.sketch_width, 40);
    EXPECT_DOUBLE_EQ(report.passes, 3 + q);
    // The exact modes explain at least as much as any 30 (optimality), at most the bound more.
    deficit[q] = gram.variance_kept - randomized.variance_kept;
    EXPECT_GE(deficit[q], -1e-12) << q;
    EXPECT_LE(deficit[q], report.unexplained_bound) << q;
    EXPECT_GT(report.unexplained_bound, 0) << q;
    // With the power iterations the leading modes are the exact ones (without: sine 0.38).
    if (q == 2) {
      EXPECT_LT(subspaceSine(randomized.modes, gram.modes.leftCols(3)), 0.02);
    }
  }
  // On this flat spectrum (mode 30 has 1.3 times the variance of mode 40) the power iterations
  // take the sketch's 30 modes to within 0.6 % of the exact ones' share, 5 times nearer than none.
  EXPECT_LT(deficit[2], 0.01);
  EXPECT_LT(deficit[2], 0.3 * deficit[0]);
}

TEST(RandomizedTexturePca, WidensTheSketchUntilTheFractionIsReached) {
  const Synthetic s = slowSpectrum(300, 200, 80, 13);
  TexturePcaOptions options;
  options.variance_fraction = 0.9;
  options.block_size = 32;
  const AppearanceModel gram = gramModelOf(s, options);
  MatrixTextureSource b(s.textures);
  options.method = TexturePcaMethod::kRandomized;
  options.sketch_width = 8;
  TexturePcaReport report;
  const AppearanceModel randomized = textureModel(b, options, &report);
  EXPECT_GT(report.sketch_width, 8);
  EXPECT_GE(randomized.variance_kept, 0.9 * (1 - 1e-12));
  EXPECT_GE(report.sketch_width, randomized.modeCount() + kSketchOversampling);
  EXPECT_NEAR(randomized.modeCount(), gram.modeCount(), 1);
}

TEST(RandomizedTexturePca, GivesTheSameModelForAnyBlockSize) {
  const Synthetic s = slowSpectrum(200, 90, 30, 14);
  TexturePcaOptions options;
  options.method = TexturePcaMethod::kRandomized;
  options.max_modes = 12;
  std::map<int, AppearanceModel> models;
  for (int block : {1, 7, 1000}) {
    options.block_size = block;
    MatrixTextureSource source(s.textures);
    models[block] = textureModel(source, options);
  }
  for (int block : {1, 7})
    EXPECT_LT((models[block].modes - models[1000].modes).cwiseAbs().maxCoeff(), 1e-9) << block;
}

TEST(RandomizedTexturePca, AutoIsExactUpToItsLimitAndNamesParse) {
  EXPECT_EQ(resolvedTexturePcaMethod(TexturePcaMethod::kAuto, kGramMaxTextures),
            TexturePcaMethod::kGram);
  EXPECT_EQ(resolvedTexturePcaMethod(TexturePcaMethod::kAuto, kGramMaxTextures + 1),
            TexturePcaMethod::kRandomized);
  EXPECT_EQ(resolvedTexturePcaMethod(TexturePcaMethod::kGram, 1000000), TexturePcaMethod::kGram);
  for (TexturePcaMethod m :
       {TexturePcaMethod::kAuto, TexturePcaMethod::kGram, TexturePcaMethod::kRandomized})
    EXPECT_EQ(texturePcaMethodFromName(texturePcaMethodName(m)), m);
  EXPECT_THROW(texturePcaMethodFromName("svd"), Error);
  const Synthetic s = slowSpectrum(50, 10, 5, 15);
  MatrixTextureSource source(s.textures);
  TexturePcaOptions options;
  options.sketch_width = -1;
  EXPECT_THROW(textureModel(source, options), Error);
}

}  // namespace
}  // namespace aam25d
