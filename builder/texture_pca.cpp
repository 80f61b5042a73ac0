#include "builder/texture_pca.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <utility>

#include "common/error.h"

namespace aam25d {

TextureSource::~TextureSource() = default;

MatrixTextureSource::MatrixTextureSource(Eigen::MatrixXf textures)
    : textures_(std::move(textures)) {}

int MatrixTextureSource::count() const { return static_cast<int>(textures_.cols()); }

int MatrixTextureSource::pixels() const { return static_cast<int>(textures_.rows()); }

void MatrixTextureSource::texture(int i, Eigen::VectorXf* out) {
  if (i < 0 || i >= count())
    throw Error("texture " + std::to_string(i) + " out of range (" + std::to_string(count()) +
                " textures)");
  *out = textures_.col(i);
}

namespace {

using Eigen::Index;

// Below this fraction of the largest eigenvalue of G, X v / sqrt(lambda) is mostly rounding.
constexpr double kNullEigenvalue = 1e-9;

// Reads textures from the source, checking every one (a source is read several times and must
// not hand out garbage on a later pass either).
class TextureReader {
 public:
  explicit TextureReader(TextureSource& source) : source_(source), pixels_(source.pixels()) {}

  const Eigen::VectorXf& read(int i) {
    source_.texture(i, &buffer_);
    if (buffer_.size() != pixels_)
      throw Error("texture " + std::to_string(i) + " has " + std::to_string(buffer_.size()) +
                  " values, expected " + std::to_string(pixels_));
    if (!buffer_.allFinite())
      throw Error("texture " + std::to_string(i) + " has non-finite values (NaN or inf)");
    return buffer_;
  }

  // Textures [first, first + n) minus the mean, as the columns of *block.
  void readCentred(int first, int n, const Eigen::VectorXd& mean, Eigen::MatrixXd* block) {
    block->resize(pixels_, n);
    for (int k = 0; k < n; ++k) block->col(k) = read(first + k).cast<double>() - mean;
  }

 private:
  TextureSource& source_;
  Index pixels_;
  Eigen::VectorXf buffer_;
};

void report(const TexturePcaOptions& options, const char* stage, int done, int total) {
  if (options.progress) options.progress(stage, done, total);
}

// Orthonormalises the columns of *q in place, keeping their order and signs (CholeskyQR twice:
// stable for the nearly orthonormal eigen-images, and GEMM-fast unlike column-wise Gram-Schmidt).
void reorthonormalise(Eigen::MatrixXd* q) {
  if (q->cols() == 0) return;
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(q->cols(), q->cols());
    gram.selfadjointView<Eigen::Lower>().rankUpdate(q->transpose());
    Eigen::LLT<Eigen::MatrixXd> llt(gram);
    if (llt.info() != Eigen::Success)
      throw Error("texture PCA: the eigen-images are numerically dependent");
    // q <- q U^-1 with U^T U = q^T q, so that (q U^-1)^T (q U^-1) = I.
    llt.matrixU().solveInPlace<Eigen::OnTheRight>(*q);
  }
}

}  // namespace

Eigen::MatrixXd orthonormalGainOffset(const Eigen::MatrixXd& modes, const Eigen::VectorXd& mean) {
  if (mean.size() == 0) throw Error("gain/offset images: the mean texture is empty");
  if (modes.rows() != mean.size())
    throw Error("gain/offset images: the modes have " + std::to_string(modes.rows()) +
                " pixels, the mean texture " + std::to_string(mean.size()));
  if (!mean.allFinite() || !modes.allFinite())
    throw Error("gain/offset images: non-finite values in the mean texture or modes");
  Eigen::MatrixXd result(mean.size(), 2);
  result.col(0) = mean;
  result.col(1).setOnes();
  for (Index c = 0; c < 2; ++c) {
    auto v = result.col(c);
    const double original = v.norm();
    // Twice, because one pass of Gram-Schmidt leaves O(eps * condition) of each direction.
    for (int pass = 0; pass < 2; ++pass) {
      for (Index k = 0; k < modes.cols(); ++k) v -= modes.col(k).dot(v) * modes.col(k);
      for (Index d = 0; d < c; ++d) v -= result.col(d).dot(v) * result.col(d);
    }
    const double norm = v.norm();
    if (!(norm > 1e-8 * original))
      throw Error(c == 0 ? "gain/offset images: the mean texture lies in the span of the texture "
                           "modes, so gain cannot be modelled"
                         : "gain/offset images: the constant image lies in the span of the "
                           "texture modes and the mean (a constant mean texture?), so offset "
                           "cannot be modelled");
    v /= norm;
  }
  return result;
}

AppearanceModel textureModel(TextureSource& source, const TexturePcaOptions& options) {
  const int n = source.count();
  const int pixels = source.pixels();
  if (n < 2)
    throw Error("texture PCA needs at least two training textures, got " + std::to_string(n));
  if (pixels <= 0) throw Error("texture PCA: the textures are empty (0 pixels)");
  if (!(options.variance_fraction > 0 && options.variance_fraction <= 1))
    throw Error("texture PCA: the variance fraction must lie in (0, 1]");
  if (options.max_modes < -1) throw Error("texture PCA: max_modes must be -1 (no limit) or >= 0");
  if (options.block_size < 1) throw Error("texture PCA: the block size must be at least 1");
  const int block = std::min(options.block_size, n);
  const int blocks = (n + block - 1) / block;
  auto first = [&](int b) { return b * block; };
  auto size = [&](int b) { return std::min(block, n - b * block); };
  TextureReader reader(source);

  // Pass 1: the mean A0.
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(pixels);
  for (int i = 0; i < n; ++i) {
    mean += reader.read(i).cast<double>();
    if ((i + 1) % block == 0 || i + 1 == n) report(options, "texture mean", i + 1, n);
  }
  mean /= n;

  Eigen::VectorXd lambda;   // kept eigenvalues of G, decreasing
  Eigen::MatrixXd weights;  // N x m: v_i / sqrt(lambda_i)
  double trace = 0;
  {
    // Pass 2: the lower triangle of G, block pairs (j >= i); all SelfAdjointEigenSolver reads.
    Eigen::MatrixXd gram(n, n);
    {
      Eigen::MatrixXd xi, xj;
      const int pairs = blocks * (blocks + 1) / 2;
      int done = 0;
      for (int bi = 0; bi < blocks; ++bi) {
        reader.readCentred(first(bi), size(bi), mean, &xi);
        gram.block(first(bi), first(bi), size(bi), size(bi)).noalias() = xi.transpose() * xi;
        report(options, "texture Gram matrix", ++done, pairs);
        for (int bj = bi + 1; bj < blocks; ++bj) {
          reader.readCentred(first(bj), size(bj), mean, &xj);
          gram.block(first(bj), first(bi), size(bj), size(bi)).noalias() = xj.transpose() * xi;
          report(options, "texture Gram matrix", ++done, pairs);
        }
      }
    }  // frees the blocks before the eigensolver doubles the N^2 storage
    trace = gram.diagonal().sum();

    report(options, "texture eigen-decomposition", 0, 1);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(gram);
    if (eigen.info() != Eigen::Success)
      throw Error("texture PCA: the eigen-decomposition of the Gram matrix did not converge");
    gram.resize(0, 0);
    report(options, "texture eigen-decomposition", 1, 1);

    // Choose m: the fewest modes reaching the fraction, at most max_modes, none numerically null.
    // Centring leaves rank <= N - 1.
    const Eigen::VectorXd all = eigen.eigenvalues().reverse();
    const Index limit = options.max_modes >= 0 ? std::min<Index>(options.max_modes, n - 1) : n - 1;
    const double floor = kNullEigenvalue * std::max(all[0], 0.0);
    Index keep = 0;
    double kept = 0;
    while (keep < limit && trace > 0 && kept < options.variance_fraction * trace * (1 - 1e-12) &&
           all[keep] > floor && all[keep] > 0) {
      kept += all[keep];
      ++keep;
    }
    lambda = all.head(keep);
    weights.resize(n, keep);
    for (Index k = 0; k < keep; ++k)
      weights.col(k) = eigen.eigenvectors().col(n - 1 - k) / std::sqrt(lambda[k]);
  }  // frees G's eigenvectors before pass 3

  // Pass 3: the eigen-images A = X V Lambda^-1/2.
  const Index m = lambda.size();
  Eigen::MatrixXd modes = Eigen::MatrixXd::Zero(pixels, m);
  if (m > 0) {
    Eigen::MatrixXd xb;
    for (int b = 0; b < blocks; ++b) {
      reader.readCentred(first(b), size(b), mean, &xb);
      modes.noalias() += xb * weights.middleRows(first(b), size(b));
      report(options, "texture eigen-images", first(b) + size(b), n);
    }
  }
  reorthonormalise(&modes);
  for (Index k = 0; k < m; ++k) {  // deterministic signs
    Index at;
    modes.col(k).cwiseAbs().maxCoeff(&at);
    if (modes(at, k) < 0) modes.col(k) *= -1;
  }

  AppearanceModel model;
  model.gain_offset = orthonormalGainOffset(modes, mean);
  model.mean = std::move(mean);
  model.modes = std::move(modes);
  model.variances = lambda / double(n - 1);
  model.variance_kept = trace > 0 ? lambda.sum() / trace : 1.0;
  model.training_textures = n;
  return model;
}

}  // namespace aam25d
