#include "builder/texture_blocks.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "builder/texture_pca.h"
#include "common/error.h"
#include "subspace_fixture.h"

namespace aam25d {
namespace {

using test::subspaceSine;

// Low-rank textures plus noise: 40 textures of 300 pixels.
Eigen::MatrixXf lowRankTextures(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0, 1);
  const Eigen::MatrixXf basis = Eigen::MatrixXf::NullaryExpr(300, 6, [&] { return g(rng); });
  Eigen::MatrixXf c = Eigen::MatrixXf::NullaryExpr(6, 40, [&] { return g(rng); });
  for (int k = 0; k < 6; ++k) c.row(k) *= 20.0f / (k + 1);
  Eigen::MatrixXf noise = Eigen::MatrixXf::NullaryExpr(300, 40, [&] { return 0.1f * g(rng); });
  return (basis * c + noise).array() + 100.0f;
}

// The blocks as a cluster holds them: blocks of `block` textures, each pass's partial sums
// added in reverse block order, every product made by the texture_block kernels.
class ReversedBlocks : public TextureBlocks {
 public:
  ReversedBlocks(const Eigen::MatrixXf& textures, int block) : t_(textures), block_(block) {}
  int count() const override { return static_cast<int>(t_.cols()); }
  int pixels() const override { return static_cast<int>(t_.rows()); }
  Eigen::VectorXd sum() override {
    Eigen::VectorXd s = Eigen::VectorXd::Zero(pixels());
    for (int b = blocks() - 1; b >= 0; --b) s += texture_block::sum(block(b));
    return s;
  }
  Eigen::MatrixXd gram(const Eigen::VectorXd& mean) override {
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(count(), count());
    for (int i = blocks() - 1; i >= 0; --i)
      for (int j = i; j < blocks(); ++j)
        g.block(first(j), first(i), size(j), size(i)) = texture_block::cross(
            texture_block::centred(block(j), mean), texture_block::centred(block(i), mean));
    return g;
  }
  Eigen::MatrixXd times(const Eigen::VectorXd& mean, const Eigen::MatrixXd& w,
                        double* sum_squares) override {
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(pixels(), w.cols());
    if (sum_squares) *sum_squares = 0;
    for (int b = blocks() - 1; b >= 0; --b) {
      const Eigen::MatrixXd x = texture_block::centred(block(b), mean);
      if (sum_squares) *sum_squares += x.squaredNorm();
      out += texture_block::times(x, w.middleRows(first(b), size(b)));
    }
    return out;
  }
  Eigen::MatrixXd powerStep(const Eigen::VectorXd& mean, const Eigen::MatrixXd& q) override {
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(pixels(), q.cols());
    for (int b = blocks() - 1; b >= 0; --b)
      out += texture_block::powerStep(texture_block::centred(block(b), mean), q);
    return out;
  }
  Eigen::MatrixXd projectedGram(const Eigen::VectorXd& mean, const Eigen::MatrixXd& q) override {
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(q.cols(), q.cols());
    for (int b = blocks() - 1; b >= 0; --b)
      out += texture_block::projectedGram(texture_block::centred(block(b), mean), q);
    return out;
  }
  long long reads() const override { return 0; }

 private:
  int blocks() const { return (count() + block_ - 1) / block_; }
  int first(int b) const { return b * block_; }
  int size(int b) const { return std::min(block_, count() - first(b)); }
  Eigen::MatrixXf block(int b) const { return t_.middleCols(first(b), size(b)); }
  Eigen::MatrixXf t_;
  int block_;
};

// A model from blocks summed in another order and size equals the local one's to rounding,
// for both methods: what lets a cluster build (python/aam25d_dask_build.py) match a local one.
TEST(TextureBlocks, AnyBlockSizeAndOrderGivesTheLocalModel) {
  const Eigen::MatrixXf textures = lowRankTextures(7);
  for (TexturePcaMethod method : {TexturePcaMethod::kGram, TexturePcaMethod::kRandomized}) {
    TexturePcaOptions options;
    options.method = method;
    options.block_size = 16;
    MatrixTextureSource source(textures);
    const AppearanceModel local = textureModel(source, options);
    ReversedBlocks reversed(textures, 7);
    const AppearanceModel other = textureModel(reversed, options);
    ASSERT_EQ(local.modeCount(), other.modeCount()) << texturePcaMethodName(method);
    EXPECT_GE(local.modeCount(), 3);
    EXPECT_LT(subspaceSine(local.modes, other.modes), 1e-9) << texturePcaMethodName(method);
    EXPECT_LT((local.modes - other.modes).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((local.mean - other.mean).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT(
        ((local.variances - other.variances).array() / local.variances.array()).abs().maxCoeff(),
        1e-9);
  }
}

// The local blocks read each texture once per pass and check what they read.
TEST(TextureBlocks, SourceBlocksCountTheirReadsAndRefuseBadTextures) {
  Eigen::MatrixXf textures = lowRankTextures(3);
  MatrixTextureSource source(textures);
  SourceTextureBlocks blocks(source, 16);
  const Eigen::VectorXd mean = blocks.sum() / blocks.count();
  EXPECT_EQ(blocks.reads(), 40);
  const Eigen::MatrixXd g = blocks.gram(mean);
  const Eigen::MatrixXd x = textures.cast<double>().colwise() - mean;
  const Eigen::MatrixXd exact = x.transpose() * x;
  EXPECT_LT((Eigen::MatrixXd(g.triangularView<Eigen::Lower>()) -
             Eigen::MatrixXd(exact.triangularView<Eigen::Lower>()))
                .cwiseAbs()
                .maxCoeff(),
            1e-6 * exact.diagonal().maxCoeff());
  // The mean's pass, then the Gram pass: blocks of 16, 16 and 8, block j read for each i <= j.
  EXPECT_EQ(blocks.reads(), 40 + (16 + 16 + 8) + (16 + 8) + 8);
  textures(5, 21) = std::numeric_limits<float>::quiet_NaN();
  MatrixTextureSource bad(textures);
  SourceTextureBlocks bad_blocks(bad, 16);
  try {
    bad_blocks.sum();
    FAIL() << "a NaN texture was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("texture 21"), std::string::npos) << e.what();
  }
  EXPECT_THROW(texture_block::times(x.leftCols(3), Eigen::MatrixXd::Ones(4, 2)), Error);
}

}  // namespace
}  // namespace aam25d
