#include "builder/texture_pca.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <utility>

#include "builder/texture_blocks.h"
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

// What a method found: the kept eigenvalues of X^T X (decreasing), the eigen-images, the total.
struct Modes {
  Eigen::VectorXd lambda;
  Eigen::MatrixXd images;  // P x m
  double trace = 0;        // the centred textures' sum of squares
};

// The fewest leading eigenvalues reaching the fraction of `trace`, at most `limit`, none
// numerically null.
Index modesToKeep(const Eigen::VectorXd& decreasing, double trace, double fraction, Index limit) {
  const double floor = kNullEigenvalue * std::max(decreasing.size() ? decreasing[0] : 0.0, 0.0);
  Index keep = 0;
  double kept = 0;
  while (keep < limit && keep < decreasing.size() && trace > 0 &&
         kept < fraction * trace * (1 - 1e-12) && decreasing[keep] > floor &&
         decreasing[keep] > 0) {
    kept += decreasing[keep];
    ++keep;
  }
  return keep;
}

bool reachesFraction(const Eigen::VectorXd& lambda, double trace, double fraction) {
  return trace <= 0 || lambda.sum() >= fraction * trace * (1 - 1e-12);
}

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

namespace {

// Passes 2 and 3 of the exact PCA (the header's method).
Modes gramModes(TextureBlocks& blocks, const Eigen::VectorXd& mean,
                const TexturePcaOptions& options, Index limit) {
  const int n = blocks.count();
  Modes out;
  Eigen::MatrixXd weights;  // N x m: v_i / sqrt(lambda_i)
  {
    // Pass 2: the lower triangle of G; all SelfAdjointEigenSolver reads.
    Eigen::MatrixXd gram = blocks.gram(mean);
    out.trace = gram.diagonal().sum();

    report(options, "texture eigen-decomposition", 0, 1);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(gram);
    if (eigen.info() != Eigen::Success)
      throw Error("texture PCA: the eigen-decomposition of the Gram matrix did not converge");
    gram.resize(0, 0);
    report(options, "texture eigen-decomposition", 1, 1);

    const Eigen::VectorXd all = eigen.eigenvalues().reverse();
    const Index keep = modesToKeep(all, out.trace, options.variance_fraction, limit);
    out.lambda = all.head(keep);
    weights.resize(n, keep);
    for (Index k = 0; k < keep; ++k)
      weights.col(k) = eigen.eigenvectors().col(n - 1 - k) / std::sqrt(out.lambda[k]);
  }  // frees G's eigenvectors before pass 3

  // Pass 3: the eigen-images A = X V Lambda^-1/2.
  out.images = out.lambda.size() > 0 ? blocks.times(mean, weights, nullptr)
                                     : Eigen::MatrixXd::Zero(blocks.pixels(), 0);
  return out;
}

// Rows [first, first + rows) of the Gaussian test matrix Omega (N x width): row i depends on
// the seed and i alone.
void testMatrixRows(unsigned long long seed, int first, int rows, int width, Eigen::MatrixXd* out) {
  out->resize(rows, width);
  for (int r = 0; r < rows; ++r) {
    std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + static_cast<unsigned long long>(first + r));
    std::normal_distribution<double> normal;
    for (int c = 0; c < width; ++c) (*out)(r, c) = normal(rng);
  }
}

// An orthonormal basis of y's columns (Householder QR: a sketch can be rank deficient).
Eigen::MatrixXd orthonormalBasis(const Eigen::MatrixXd& y) {
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(y);
  return qr.householderQ() * Eigen::MatrixXd::Identity(y.rows(), y.cols());
}

// The randomised subspace iteration of the header, widening the sketch until it holds the
// modes the fraction needs.
Modes randomizedModes(TextureBlocks& blocks, const Eigen::VectorXd& mean,
                      const TexturePcaOptions& options, Index limit, TexturePcaReport* rep) {
  const int n = blocks.count();
  int width = options.sketch_width > 0 ? options.sketch_width
              : options.max_modes >= 0 ? options.max_modes + kSketchOversampling
                                       : 64;
  Eigen::MatrixXd omega;
  while (true) {
    width = std::max(1, std::min(width, n));
    const std::string label = "randomised texture PCA (sketch " + std::to_string(width) + ")";
    const int passes = options.power_iterations + 2;
    int pass = 0;
    // Pass: the sketch Y = X Omega, and the total sum of squares.
    Modes out;
    testMatrixRows(options.seed, 0, n, width, &omega);
    Eigen::MatrixXd q = orthonormalBasis(blocks.times(mean, omega, &out.trace));
    omega.resize(0, 0);
    report(options, label.c_str(), ++pass, passes);
    // Passes: the power iterations Y = X (X^T Q), re-orthonormalised each time.
    for (int it = 0; it < options.power_iterations; ++it) {
      q = orthonormalBasis(blocks.powerStep(mean, q));
      report(options, label.c_str(), ++pass, passes);
    }
    // Pass: S = (Q^T X)(Q^T X)^T; its trace is the variance inside span(Q), exactly.
    const Eigen::MatrixXd inside = blocks.projectedGram(mean, q);
    report(options, label.c_str(), ++pass, passes);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(
        Eigen::MatrixXd(inside.selfadjointView<Eigen::Lower>()));
    if (eigen.info() != Eigen::Success)
      throw Error("texture PCA: the eigen-decomposition of the sketch did not converge");
    const Eigen::VectorXd all = eigen.eigenvalues().reverse();
    const bool whole = width >= n;  // the sketch spans every centred texture
    const Index reliable = whole ? width : std::max(0, width - kSketchOversampling);
    const Index keep =
        modesToKeep(all, out.trace, options.variance_fraction, std::min<Index>(limit, reliable));
    out.lambda = all.head(keep);
    const bool enough =
        reachesFraction(out.lambda, out.trace, options.variance_fraction) || keep >= limit;
    // Fewer modes than the sketch can hold, yet short of the fraction: the rest are null.
    const bool null_tail = keep < reliable;
    if (enough || whole || null_tail) {
      out.images.resize(blocks.pixels(), keep);
      for (Index k = 0; k < keep; ++k)
        out.images.col(k).noalias() = q * eigen.eigenvectors().col(width - 1 - k);
      if (rep) {
        rep->sketch_width = width;
        rep->unexplained_bound =
            out.trace > 0 ? std::max(0.0, out.trace - inside.trace()) / out.trace : 0;
      }
      return out;
    }
    width *= 2;
  }
}

}  // namespace

TexturePcaMethod resolvedTexturePcaMethod(TexturePcaMethod method, int n) {
  if (method != TexturePcaMethod::kAuto) return method;
  return n <= kGramMaxTextures ? TexturePcaMethod::kGram : TexturePcaMethod::kRandomized;
}

std::string texturePcaMethodName(TexturePcaMethod method) {
  switch (method) {
    case TexturePcaMethod::kAuto:
      return "auto";
    case TexturePcaMethod::kGram:
      return "gram";
    case TexturePcaMethod::kRandomized:
      return "randomized";
  }
  return "auto";
}

TexturePcaMethod texturePcaMethodFromName(const std::string& name) {
  for (TexturePcaMethod m :
       {TexturePcaMethod::kAuto, TexturePcaMethod::kGram, TexturePcaMethod::kRandomized})
    if (texturePcaMethodName(m) == name) return m;
  throw Error("the texture PCA method is auto, gram or randomized, not '" + name + "'");
}

AppearanceModel textureModel(TextureSource& source, const TexturePcaOptions& options,
                             TexturePcaReport* report_out) {
  if (options.block_size < 1) throw Error("texture PCA: the block size must be at least 1");
  SourceTextureBlocks blocks(source, options.block_size, options.progress);
  return textureModel(blocks, options, report_out);
}

AppearanceModel textureModel(TextureBlocks& blocks, const TexturePcaOptions& options,
                             TexturePcaReport* report_out) {
  const int n = blocks.count();
  const int pixels = blocks.pixels();
  if (n < 2)
    throw Error("texture PCA needs at least two training textures, got " + std::to_string(n));
  if (pixels <= 0) throw Error("texture PCA: the textures are empty (0 pixels)");
  if (!(options.variance_fraction > 0 && options.variance_fraction <= 1))
    throw Error("texture PCA: the variance fraction must lie in (0, 1]");
  if (options.max_modes < -1) throw Error("texture PCA: max_modes must be -1 (no limit) or >= 0");
  if (options.sketch_width < 0 || options.power_iterations < 0)
    throw Error("texture PCA: the sketch width and the power iterations must be >= 0");
  const long long reads_before = blocks.reads();

  // Pass 1: the mean A0.
  Eigen::VectorXd mean = blocks.sum() / n;
  if (mean.size() != pixels)
    throw Error("texture PCA: the textures' sum has " + std::to_string(mean.size()) +
                " values, expected " + std::to_string(pixels));

  // Centring leaves rank <= N - 1.
  const Index limit = options.max_modes >= 0 ? std::min<Index>(options.max_modes, n - 1) : n - 1;
  TexturePcaReport rep;
  rep.method = resolvedTexturePcaMethod(options.method, n);
  Modes found = rep.method == TexturePcaMethod::kGram
                    ? gramModes(blocks, mean, options, limit)
                    : randomizedModes(blocks, mean, options, limit, &rep);
  rep.passes = static_cast<double>(blocks.reads() - reads_before) / n;
  if (report_out) *report_out = rep;

  Eigen::MatrixXd& modes = found.images;
  const Index m = found.lambda.size();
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
  model.variances = found.lambda / double(n - 1);
  model.variance_kept = found.trace > 0 ? found.lambda.sum() / found.trace : 1.0;
  model.training_textures = n;
  return model;
}

}  // namespace aam25d
