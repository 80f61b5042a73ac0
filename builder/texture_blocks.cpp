#include "builder/texture_blocks.h"

#include <algorithm>
#include <string>

#include "builder/texture_pca.h"
#include "common/error.h"

namespace aam25d {

TextureBlocks::~TextureBlocks() = default;

namespace texture_block {

void check(const Eigen::MatrixXf& textures, int first, int pixels) {
  if (textures.rows() != pixels)
    throw Error("texture " + std::to_string(first) + " has " + std::to_string(textures.rows()) +
                " values, expected " + std::to_string(pixels));
  for (Eigen::Index k = 0; k < textures.cols(); ++k)
    if (!textures.col(k).allFinite())
      throw Error("texture " + std::to_string(first + k) + " has non-finite values (NaN or inf)");
}

Eigen::VectorXd sum(const Eigen::MatrixXf& textures) {
  Eigen::VectorXd s = Eigen::VectorXd::Zero(textures.rows());
  for (Eigen::Index k = 0; k < textures.cols(); ++k) s += textures.col(k).cast<double>();
  return s;
}

Eigen::MatrixXd centred(const Eigen::MatrixXf& textures, const Eigen::VectorXd& mean) {
  if (mean.size() != textures.rows())
    throw Error("a texture block has " + std::to_string(textures.rows()) +
                " values per texture, the mean " + std::to_string(mean.size()));
  Eigen::MatrixXd x(textures.rows(), textures.cols());
  for (Eigen::Index k = 0; k < textures.cols(); ++k)
    x.col(k) = textures.col(k).cast<double>() - mean;
  return x;
}

Eigen::MatrixXd cross(const Eigen::MatrixXd& x_row, const Eigen::MatrixXd& x_col) {
  return x_row.transpose() * x_col;
}

Eigen::MatrixXd times(const Eigen::MatrixXd& x, const Eigen::MatrixXd& w_rows) {
  if (w_rows.rows() != x.cols())
    throw Error("a texture block of " + std::to_string(x.cols()) + " textures met " +
                std::to_string(w_rows.rows()) + " rows of weights");
  return x * w_rows;
}

Eigen::MatrixXd powerStep(const Eigen::MatrixXd& x, const Eigen::MatrixXd& q) {
  const Eigen::MatrixXd z = x.transpose() * q;
  return x * z;
}

Eigen::MatrixXd projectedGram(const Eigen::MatrixXd& x, const Eigen::MatrixXd& q) {
  const Eigen::MatrixXd z = q.transpose() * x;
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(q.cols(), q.cols());
  s.selfadjointView<Eigen::Lower>().rankUpdate(z);
  return s;
}

}  // namespace texture_block

SourceTextureBlocks::SourceTextureBlocks(TextureSource& source, int block_size, Progress progress)
    : source_(source),
      n_(source.count()),
      pixels_(source.pixels()),
      block_(std::max(1, std::min(block_size, n_))),
      progress_(std::move(progress)) {
  if (block_size < 1) throw Error("texture PCA: the block size must be at least 1");
}

const Eigen::MatrixXf& SourceTextureBlocks::read(int b) {
  block_buffer_.resize(pixels_, size(b));
  for (int k = 0; k < size(b); ++k) {
    source_.texture(first(b) + k, &texture_buffer_);
    if (texture_buffer_.size() != pixels_)
      throw Error("texture " + std::to_string(first(b) + k) + " has " +
                  std::to_string(texture_buffer_.size()) + " values, expected " +
                  std::to_string(pixels_));
    block_buffer_.col(k) = texture_buffer_;
  }
  reads_ += size(b);
  texture_block::check(block_buffer_, first(b), pixels_);
  return block_buffer_;
}

void SourceTextureBlocks::report(const char* stage, int done, int total) const {
  if (progress_) progress_(stage, done, total);
}

Eigen::VectorXd SourceTextureBlocks::sum() {
  Eigen::VectorXd s = Eigen::VectorXd::Zero(pixels_);
  for (int b = 0; b < blocks(); ++b) {
    s += texture_block::sum(read(b));
    report("texture mean", first(b) + size(b), n_);
  }
  return s;
}

Eigen::MatrixXd SourceTextureBlocks::gram(const Eigen::VectorXd& mean) {
  // Block i is held while the blocks j > i stream past: a source is read about
  // N (N / block + 1) / 2 times.
  Eigen::MatrixXd g(n_, n_);
  const int pairs = blocks() * (blocks() + 1) / 2;
  int done = 0;
  for (int bi = 0; bi < blocks(); ++bi) {
    const Eigen::MatrixXd xi = texture_block::centred(read(bi), mean);
    g.block(first(bi), first(bi), size(bi), size(bi)) = texture_block::cross(xi, xi);
    report("texture Gram matrix", ++done, pairs);
    for (int bj = bi + 1; bj < blocks(); ++bj) {
      const Eigen::MatrixXd xj = texture_block::centred(read(bj), mean);
      g.block(first(bj), first(bi), size(bj), size(bi)) = texture_block::cross(xj, xi);
      report("texture Gram matrix", ++done, pairs);
    }
  }
  return g;
}

Eigen::MatrixXd SourceTextureBlocks::times(const Eigen::VectorXd& mean, const Eigen::MatrixXd& w,
                                           double* sum_squares) {
  if (w.rows() != n_)
    throw Error("texture PCA: weights of " + std::to_string(w.rows()) + " rows for " +
                std::to_string(n_) + " textures");
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(pixels_, w.cols());
  if (sum_squares) *sum_squares = 0;
  for (int b = 0; b < blocks(); ++b) {
    const Eigen::MatrixXd x = texture_block::centred(read(b), mean);
    if (sum_squares) *sum_squares += x.squaredNorm();
    out += texture_block::times(x, w.middleRows(first(b), size(b)));
    report("texture pass", first(b) + size(b), n_);
  }
  return out;
}

Eigen::MatrixXd SourceTextureBlocks::powerStep(const Eigen::VectorXd& mean,
                                               const Eigen::MatrixXd& q) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(pixels_, q.cols());
  for (int b = 0; b < blocks(); ++b) {
    out += texture_block::powerStep(texture_block::centred(read(b), mean), q);
    report("texture pass", first(b) + size(b), n_);
  }
  return out;
}

Eigen::MatrixXd SourceTextureBlocks::projectedGram(const Eigen::VectorXd& mean,
                                                   const Eigen::MatrixXd& q) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(q.cols(), q.cols());
  for (int b = 0; b < blocks(); ++b) {
    out += texture_block::projectedGram(texture_block::centred(read(b), mean), q);
    report("texture pass", first(b) + size(b), n_);
  }
  return out;
}

}  // namespace aam25d
