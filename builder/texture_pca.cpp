#include "builder/texture_pca.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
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
    ++reads_;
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

  Index pixels() const { return pixels_; }
  long long reads() const { return reads_; }

 private:
  TextureSource& source_;
  Index pixels_;
  Eigen::VectorXf buffer_;
  long long reads_ = 0;
};

// The textures in blocks of `block`: [first(b), first(b) + size(b)).
struct Blocks {
  int n, block, count;
  Blocks(int n_, int block_) : n(n_), block(std::min(block_, n_)), count((n + block - 1) / block) {}
  int first(int b) const { return b * block; }
  int size(int b) const { return std::min(block, n - b * block); }
};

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
Modes gramModes(TextureReader& reader, const Eigen::VectorXd& mean, const Blocks& blocks,
                const TexturePcaOptions& options, Index limit) {
  const int n = blocks.n;
  Modes out;
  Eigen::MatrixXd weights;  // N x m: v_i / sqrt(lambda_i)
  {
    // Pass 2: the lower triangle of G, block pairs (j >= i); all SelfAdjointEigenSolver reads.
    Eigen::MatrixXd gram(n, n);
    {
      Eigen::MatrixXd xi, xj;
      const int pairs = blocks.count * (blocks.count + 1) / 2;
      int done = 0;
      for (int bi = 0; bi < blocks.count; ++bi) {
        const int fi = blocks.first(bi), si = blocks.size(bi);
        reader.readCentred(fi, si, mean, &xi);
        gram.block(fi, fi, si, si).noalias() = xi.transpose() * xi;
        report(options, "texture Gram matrix", ++done, pairs);
        for (int bj = bi + 1; bj < blocks.count; ++bj) {
          reader.readCentred(blocks.first(bj), blocks.size(bj), mean, &xj);
          gram.block(blocks.first(bj), fi, blocks.size(bj), si).noalias() = xj.transpose() * xi;
          report(options, "texture Gram matrix", ++done, pairs);
        }
      }
    }  // frees the blocks before the eigensolver doubles the N^2 storage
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
  out.images = Eigen::MatrixXd::Zero(reader.pixels(), out.lambda.size());
  if (out.lambda.size() > 0) {
    Eigen::MatrixXd xb;
    for (int b = 0; b < blocks.count; ++b) {
      reader.readCentred(blocks.first(b), blocks.size(b), mean, &xb);
      out.images.noalias() += xb * weights.middleRows(blocks.first(b), blocks.size(b));
      report(options, "texture eigen-images", blocks.first(b) + blocks.size(b), n);
    }
  }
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
Modes randomizedModes(TextureReader& reader, const Eigen::VectorXd& mean, const Blocks& blocks,
                      const TexturePcaOptions& options, Index limit, TexturePcaReport* rep) {
  const int n = blocks.n;
  int width = options.sketch_width > 0 ? options.sketch_width
              : options.max_modes >= 0 ? options.max_modes + kSketchOversampling
                                       : 64;
  Eigen::MatrixXd xb, omega, z;
  while (true) {
    width = std::max(1, std::min(width, n));
    const std::string label = "randomised texture PCA (sketch " + std::to_string(width) + ")";
    const int passes = options.power_iterations + 2;
    int pass = 0;
    // Pass: the sketch Y = X Omega, and the total sum of squares.
    Modes out;
    Eigen::MatrixXd y = Eigen::MatrixXd::Zero(reader.pixels(), width);
    for (int b = 0; b < blocks.count; ++b) {
      reader.readCentred(blocks.first(b), blocks.size(b), mean, &xb);
      out.trace += xb.squaredNorm();
      testMatrixRows(options.seed, blocks.first(b), blocks.size(b), width, &omega);
      y.noalias() += xb * omega;
    }
    report(options, label.c_str(), ++pass, passes);
    Eigen::MatrixXd q = orthonormalBasis(y);
    // Passes: the power iterations Y = X (X^T Q), re-orthonormalised each time.
    for (int it = 0; it < options.power_iterations; ++it) {
      y.setZero();
      for (int b = 0; b < blocks.count; ++b) {
        reader.readCentred(blocks.first(b), blocks.size(b), mean, &xb);
        z.noalias() = xb.transpose() * q;
        y.noalias() += xb * z;
      }
      q = orthonormalBasis(y);
      report(options, label.c_str(), ++pass, passes);
    }
    y.resize(0, 0);
    // Pass: S = (Q^T X)(Q^T X)^T; its trace is the variance inside span(Q), exactly.
    Eigen::MatrixXd inside = Eigen::MatrixXd::Zero(width, width);
    for (int b = 0; b < blocks.count; ++b) {
      reader.readCentred(blocks.first(b), blocks.size(b), mean, &xb);
      z.noalias() = q.transpose() * xb;
      inside.selfadjointView<Eigen::Lower>().rankUpdate(z);
    }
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
      out.images.resize(reader.pixels(), keep);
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
  const int n = source.count();
  const int pixels = source.pixels();
  if (n < 2)
    throw Error("texture PCA needs at least two training textures, got " + std::to_string(n));
  if (pixels <= 0) throw Error("texture PCA: the textures are empty (0 pixels)");
  if (!(options.variance_fraction > 0 && options.variance_fraction <= 1))
    throw Error("texture PCA: the variance fraction must lie in (0, 1]");
  if (options.max_modes < -1) throw Error("texture PCA: max_modes must be -1 (no limit) or >= 0");
  if (options.block_size < 1) throw Error("texture PCA: the block size must be at least 1");
  if (options.sketch_width < 0 || options.power_iterations < 0)
    throw Error("texture PCA: the sketch width and the power iterations must be >= 0");
  const Blocks blocks(n, options.block_size);
  TextureReader reader(source);

  // Pass 1: the mean A0.
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(pixels);
  for (int i = 0; i < n; ++i) {
    mean += reader.read(i).cast<double>();
    if ((i + 1) % blocks.block == 0 || i + 1 == n) report(options, "texture mean", i + 1, n);
  }
  mean /= n;

  // Centring leaves rank <= N - 1.
  const Index limit = options.max_modes >= 0 ? std::min<Index>(options.max_modes, n - 1) : n - 1;
  TexturePcaReport rep;
  rep.method = resolvedTexturePcaMethod(options.method, n);
  Modes found = rep.method == TexturePcaMethod::kGram
                    ? gramModes(reader, mean, blocks, options, limit)
                    : randomizedModes(reader, mean, blocks, options, limit, &rep);
  rep.passes = static_cast<double>(reader.reads()) / n;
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
