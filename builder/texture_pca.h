#pragma once
// Low-memory PCA of the warped training textures (paper section 2.3, eq. 10) and the gain/offset
// images A_{m+1} = A0, A_{m+2} = 1 orthonormalised against the eigen-images.
//
// Method. The N textures (P pixels each) are never all in memory: they are read from a
// TextureSource in blocks of `block_size` textures, in three passes.
//   1. The mean A0, accumulated in double.
//   2. The N x N Gram matrix G = X^T X of the centred textures X = [T_1 - A0, ..., T_N - A0],
//      one block pair (i <= j) at a time with Eigen matrix products. Block i is held while blocks
//      j > i are streamed, so a source is read about N * (N / block_size + 1) / 2 times in all.
//   3. After the eigen-decomposition G v_i = lambda_i v_i (SelfAdjointEigenSolver) and the choice
//      of m modes, the eigen-images A_i = X v_i / sqrt(lambda_i), accumulated block by block.
// The eigenvalues of G are (N - 1) times those of the P x P covariance, so the mode variances are
// lambda_i / (N - 1). The eigen-images are then re-orthonormalised in double (they drift from
// orthonormality by the eigensolver's error times sqrt(lambda_1 / lambda_i)).
//
// Memory is O(N^2 + block_size * P + P * m) rather than O(N * P): G is allocated N x N but only its
// lower triangle is written (about 4 N^2 bytes resident), plus two double blocks
// (16 block_size P bytes) in pass 2; during the eigen-decomposition the blocks are freed and G's
// eigenvectors (8 N^2 bytes) are added. Measured peak at N = 8000, P = 70,000: 780 MiB.
// Time is dominated by pass 2 (N^2 P multiply-adds) and by the O(N^3) eigen-decomposition.
#include <Eigen/Core>
#include <functional>
#include <string>

#include "builder/texture_blocks.h"
#include "common/model.h"

namespace aam25d {

// The training textures, handed out one at a time (they come from image warping).
class TextureSource {
 public:
  virtual ~TextureSource();
  virtual int count() const = 0;   // N, the number of textures
  virtual int pixels() const = 0;  // P, values per texture (base mesh pixels x channels)
  // Writes texture i (0 <= i < count()) into *out, resized to pixels(). It may be called more than
  // once for the same i and must give the same values every time.
  virtual void texture(int i, Eigen::VectorXf* out) = 0;
};

// Textures held in memory, one per column (pixels x N): for tests and small builds.
class MatrixTextureSource : public TextureSource {
 public:
  explicit MatrixTextureSource(Eigen::MatrixXf textures);
  int count() const override;
  int pixels() const override;
  void texture(int i, Eigen::VectorXf* out) override;
  const Eigen::MatrixXf& textures() const { return textures_; }

 private:
  Eigen::MatrixXf textures_;
};

// How the modes are found.
//   kGram: the exact PCA above, through the N x N Gram matrix.
//   kRandomized: randomised subspace iteration on the streamed textures (Halko, Martinsson and
//     Tropp 2011, algorithm 4.4), for an N whose N^2 does not fit, or whose N^3 takes too long.
//     Passes, each reading every texture once:
//       1. the mean;
//       2. the sketch Y = X Omega, where Omega is an N x l Gaussian test matrix whose row i
//          depends on the seed and i alone (any block order or process gives the same Y);
//       3. q power iterations Y = X (X^T Q), where Q is an orthonormal basis of Y;
//       4. S = (Q^T X)(Q^T X)^T, whose eigenvectors U give the modes Q U and the variances.
//     The sketch's width l starts at max_modes + kSketchOversampling (64 without max_modes) and
//     doubles while the variance fraction needs more than l - kSketchOversampling modes. The
//     error is measured, not estimated: the last pass gives the variance outside span(Q)
//     exactly. The m modes kept explain exactly variance_kept. The exact PCA's first m modes
//     explain at most variance_kept + unexplained_bound (TexturePcaReport), by Ky Fan's
//     inequality applied to X^T X = X^T Q Q^T X + X^T (I - Q Q^T) X.
//     Memory: 16 P l + 8 l^2 + 16 block_size P bytes, plus Omega's 8 N l during the sketch's
//     pass: linear in N.
//   kAuto (default): kGram up to kGramMaxTextures textures, kRandomized beyond.
enum class TexturePcaMethod { kAuto, kGram, kRandomized };
inline constexpr int kGramMaxTextures = 8000;  // 780 MiB measured at P = 70,000 (above)
inline constexpr int kSketchOversampling = 10;

struct TexturePcaOptions {
  double variance_fraction = 0.95;  // keep the fewest modes that reach this fraction, in (0, 1]
  int max_modes = -1;               // -1: no limit; 0 keeps only the mean and gain/offset
  int block_size = 256;             // textures per block (memory: 16 * block_size * P bytes)
  TexturePcaMethod method = TexturePcaMethod::kAuto;
  int sketch_width = 0;         // kRandomized: the first sketch's width l; 0: as described above
  int power_iterations = 2;     // kRandomized: q
  unsigned long long seed = 1;  // kRandomized: the test matrix's
  // Called as (stage, done, total) while the passes run; may be empty.
  std::function<void(const std::string& stage, int done, int total)> progress;
};

// What textureModel did, for the build's log.
struct TexturePcaReport {
  TexturePcaMethod method = TexturePcaMethod::kGram;  // the method used (never kAuto)
  int sketch_width = 0;                               // kRandomized: the final sketch's width l
  double passes = 0;                                  // textures read, per texture
  // kRandomized: the share of the variance outside the final sketch's span, measured exactly.
  // The exact PCA's as many modes explain at most variance_kept + this. 0 for kGram.
  double unexplained_bound = 0;
};

// The appearance model of the source's textures. Modes whose eigenvalue is below 1e-9 of the
// largest are numerically null (the Gram matrix squares the condition number) and never kept.
// Each mode's sign makes its largest-magnitude component positive. Throws Error for fewer than
// two textures, empty or wrongly sized textures, non-finite values, bad options, or a mean (or
// constant image) that the modes already span.
AppearanceModel textureModel(TextureSource& source, const TexturePcaOptions& options = {},
                             TexturePcaReport* report = nullptr);
// The same from textures held elsewhere (builder/texture_blocks.h: on a cluster's workers);
// options.block_size is then the blocks' business. The passes' sums may run in another order,
// so the model agrees with the local one's to rounding.
AppearanceModel textureModel(TextureBlocks& blocks, const TexturePcaOptions& options = {},
                             TexturePcaReport* report = nullptr);

// The method `method` resolves to for n textures (kAuto's rule).
TexturePcaMethod resolvedTexturePcaMethod(TexturePcaMethod method, int n);
// "auto", "gram", "randomized"; nullopt-free: throws Error for another name.
TexturePcaMethod texturePcaMethodFromName(const std::string& name);
std::string texturePcaMethodName(TexturePcaMethod method);

// The gain and offset images (pixels x 2): A0 and the constant image 1, each made orthogonal to
// the orthonormal `modes` (pixels x m, m may be 0) and to each other by modified Gram-Schmidt
// applied twice, then normalised. [modes, result] is orthonormal and spans A0 and 1. Throws Error
// when sizes disagree or A0 (or 1) lies in the span of what precedes it.
Eigen::MatrixXd orthonormalGainOffset(const Eigen::MatrixXd& modes, const Eigen::VectorXd& mean);

}  // namespace aam25d
