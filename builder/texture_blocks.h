#pragma once
// The texture PCA's passes (builder/texture_pca.h) as sums over blocks of textures, so that the
// blocks can live in this process (SourceTextureBlocks) or on a cluster's workers
// (python/aam25d_dask_build.py). Each pass is a sum, over the blocks, of one block's product
// (the kernels below); only the order of that sum depends on where the blocks are, so a local
// and a distributed build agree to rounding.
//
// Notation: block b holds textures [first, first + size) as the float columns of T_b (pixels x
// size); X_b = T_b - mean (each column), computed in double.
#include <Eigen/Core>
#include <functional>
#include <string>

namespace aam25d {

class TextureSource;

// What the texture PCA asks of the N textures X = [X_0, X_1, ...].
class TextureBlocks {
 public:
  virtual ~TextureBlocks();
  virtual int count() const = 0;   // N
  virtual int pixels() const = 0;  // P
  // sum_i T_i (P).
  virtual Eigen::VectorXd sum() = 0;
  // X^T X (N x N); only its lower triangle need be written.
  virtual Eigen::MatrixXd gram(const Eigen::VectorXd& mean) = 0;
  // X W for W of N rows; *sum_squares = ||X||_F^2 when it is not null.
  virtual Eigen::MatrixXd times(const Eigen::VectorXd& mean, const Eigen::MatrixXd& w,
                                double* sum_squares) = 0;
  // X (X^T Q) for Q of P rows: a power iteration's step, in one pass.
  virtual Eigen::MatrixXd powerStep(const Eigen::VectorXd& mean, const Eigen::MatrixXd& q) = 0;
  // (Q^T X)(Q^T X)^T (l x l); only its lower triangle need be written.
  virtual Eigen::MatrixXd projectedGram(const Eigen::VectorXd& mean, const Eigen::MatrixXd& q) = 0;
  // Textures read so far (a texture read by two passes counts twice), for the PCA's report.
  virtual long long reads() const = 0;
};

// One block's share of each pass: `textures` is T_b (P x size, float), `first` its first
// texture's index (for the messages), `w_rows` the rows [first, first + size) of W.
namespace texture_block {
// Throws Error naming the texture when a column has the wrong size or a non-finite value.
void check(const Eigen::MatrixXf& textures, int first, int pixels);
Eigen::VectorXd sum(const Eigen::MatrixXf& textures);
// X_b (double).
Eigen::MatrixXd centred(const Eigen::MatrixXf& textures, const Eigen::VectorXd& mean);
// X_row^T X_col: the Gram matrix's block at (row block, column block).
Eigen::MatrixXd cross(const Eigen::MatrixXd& x_row, const Eigen::MatrixXd& x_col);
Eigen::MatrixXd times(const Eigen::MatrixXd& x, const Eigen::MatrixXd& w_rows);
Eigen::MatrixXd powerStep(const Eigen::MatrixXd& x, const Eigen::MatrixXd& q);
// Lower triangle of (Q^T X_b)(Q^T X_b)^T.
Eigen::MatrixXd projectedGram(const Eigen::MatrixXd& x, const Eigen::MatrixXd& q);
}  // namespace texture_block

// The textures of a TextureSource in blocks of `block_size`, one block in memory at a time.
// `progress` (may be empty) is called as (stage, done, total) while a pass runs.
class SourceTextureBlocks : public TextureBlocks {
 public:
  using Progress = std::function<void(const std::string& stage, int done, int total)>;
  SourceTextureBlocks(TextureSource& source, int block_size, Progress progress = {});
  int count() const override { return n_; }
  int pixels() const override { return pixels_; }
  Eigen::VectorXd sum() override;
  Eigen::MatrixXd gram(const Eigen::VectorXd& mean) override;
  Eigen::MatrixXd times(const Eigen::VectorXd& mean, const Eigen::MatrixXd& w,
                        double* sum_squares) override;
  Eigen::MatrixXd powerStep(const Eigen::VectorXd& mean, const Eigen::MatrixXd& q) override;
  Eigen::MatrixXd projectedGram(const Eigen::VectorXd& mean, const Eigen::MatrixXd& q) override;
  long long reads() const override { return reads_; }

 private:
  int blocks() const { return (n_ + block_ - 1) / block_; }
  int first(int b) const { return b * block_; }
  int size(int b) const { return std::min(block_, n_ - b * block_); }
  const Eigen::MatrixXf& read(int b);  // T_b, checked
  void report(const char* stage, int done, int total) const;

  TextureSource& source_;
  int n_, pixels_, block_;
  Progress progress_;
  Eigen::MatrixXf block_buffer_;
  Eigen::VectorXf texture_buffer_;
  long long reads_ = 0;
};

}  // namespace aam25d
