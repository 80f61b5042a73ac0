#include "fitter/internal/fit_model.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>

#include "common/error.h"
#include "common/model_levels.h"
#include "fitter/internal/inverse_compositional.h"
#include "fitter/internal/parallel.h"

namespace aam25d {

FrameGradient::FrameGradient(const TextureFrame& frame, Eigen::VectorXf sample_scale)
    : sample_scale_(std::move(sample_scale)) {
  const int n = frame.pixelCount();
  x_pair_.resize(n);
  y_pair_.resize(n);
  factor_.resize(n);
  // Central difference where both neighbours are mesh pixels, one-sided where one is, none
  // where neither is; (a, b) with derivative factor * (value[b] - value[a]).
  auto axis = [&](int self, int before, int after, Eigen::Vector2i* pair, float* factor) {
    if (before >= 0 && after >= 0) {
      *pair = {before, after};
      *factor = 0.5f;
    } else if (after >= 0) {
      *pair = {self, after};
      *factor = 1.f;
    } else if (before >= 0) {
      *pair = {before, self};
      *factor = 1.f;
    } else {
      *pair = {self, self};
      *factor = 0.f;
    }
  };
  for (int i = 0; i < n; ++i) {
    const int x = frame.pixels[i].x(), y = frame.pixels[i].y();
    axis(i, frame.indexAt(x - 1, y), frame.indexAt(x + 1, y), &x_pair_[i], &factor_[i].x());
    axis(i, frame.indexAt(x, y - 1), frame.indexAt(x, y + 1), &y_pair_[i], &factor_[i].y());
  }
}

Eigen::Matrix2Xf FrameGradient::operator()(const Eigen::VectorXf& t, int threads) const {
  const int n = static_cast<int>(factor_.size());
  if (n == 0 || t.size() % n != 0)
    throw Error("frame gradient: texture size does not match the frame");
  const bool scaled = sample_scale_.size() > 0;
  if (scaled && t.size() != sample_scale_.size())
    throw Error("frame gradient: texture size does not match the sample scales");
  const float* s = scaled ? sample_scale_.data() : nullptr;
  // The whitened texture's own values (t / s) differenced, times s at the sample.
  const auto value = [&](Eigen::Index k) { return s ? t[k] / s[k] : t[k]; };
  Eigen::Matrix2Xf g(2, t.size());
  parallelChunks(threads, static_cast<int>(t.size()), [&](int, int begin, int end) {
    Eigen::Index base = static_cast<Eigen::Index>(begin / n) * n;  // the channel's first sample
    for (int k = begin; k < end; ++k) {
      if (k - base == n) base += n;
      const int i = static_cast<int>(k - base);
      float gx = factor_[i].x() * (value(base + x_pair_[i].y()) - value(base + x_pair_[i].x()));
      float gy = factor_[i].y() * (value(base + y_pair_[i].y()) - value(base + y_pair_[i].x()));
      if (s) {
        gx *= s[k];
        gy *= s[k];
      }
      g(0, k) = gx;
      g(1, k) = gy;
    }
  });
  return g;
}

FitModel::FitModel(Model model, PixelNoise noise) : model_(std::move(model)) {
  if (model_.appearance.empty() || model_.base_mesh.empty())
    throw Error(
        "this model has no appearance model (built with --shape-only?): it cannot be fitted");
  frame_ = textureFrameOf(model_);
  pixel_runs_ = pixelRunsOf(frame_);
  const AppearanceModel& a = model_.appearance;
  const int n = frame_.pixelCount() * model_.channelCount();
  if (a.mean.size() != n) throw Error("model appearance does not match its base mesh");
  mean_ = a.mean.cast<float>();
  basis_.resize(n, a.modes.cols() + 2);
  basis_.leftCols(a.modes.cols()) = a.modes.cast<float>();
  basis_.rightCols(2) = a.gain_offset.cast<float>();
  if (a.robust_scale.size() == n) mad_scale_ = a.robust_scale.cast<float>();
  whitenAppearance(noise);
  basis_dot_mean_ = (basis_.transpose() * mean_).cast<double>();
  gradient_ = FrameGradient(frame_, sample_scale_);
  mean_gradient_ = gradient_(mean_);
  for (const Eigen::Vector3i& t : frame_.triangles) {
    const Eigen::Vector2d e1 = frame_.vertices[t[1]] - frame_.vertices[t[0]];
    const Eigen::Vector2d e2 = frame_.vertices[t[2]] - frame_.vertices[t[0]];
    base_orientation_.push_back(e1.x() * e2.y() - e1.y() * e2.x());
  }
  vertex_triangles_.resize(model_.vertexCount());
  for (size_t t = 0; t < frame_.triangles.size(); ++t)
    for (int j = 0; j < 3; ++j)
      vertex_triangles_[frame_.triangles[t][j]].push_back(static_cast<int>(t));
  for (int level = 0; level + 1 < levelCount(model_); ++level) {
    auto coarse = std::make_shared<FitModel>(levelModel(model_, level), noise);
    coarse->image_blur_ = model_.coarse_levels[level].image_blur;
    coarse_.push_back(std::move(coarse));
  }
}

FitModel::FitModel(const FitModel& prepared, Model model)
    : model_(std::move(model)),
      coarse_(prepared.coarse_),
      sample_scale_(prepared.sample_scale_),
      noise_variance_factor_(prepared.noise_variance_factor_),
      appearance_variances_(prepared.appearance_variances_),
      lambda_to_model_(prepared.lambda_to_model_),
      lambda_from_model_(prepared.lambda_from_model_),
      image_blur_(prepared.image_blur_),
      frame_(prepared.frame_),
      pixel_runs_(prepared.pixel_runs_),
      mean_(prepared.mean_),
      basis_(prepared.basis_),
      basis_dot_mean_(prepared.basis_dot_mean_),
      gradient_(prepared.gradient_),
      mean_gradient_(prepared.mean_gradient_),
      base_orientation_(prepared.base_orientation_),
      mad_scale_(prepared.mad_scale_),
      lazy_(prepared.lazy_),
      vertex_triangles_(prepared.vertex_triangles_) {
  const BaseMeshGeometry& a = prepared.model_.base_mesh;
  const BaseMeshGeometry& b = model_.base_mesh;
  if (b.vertices != a.vertices || b.pixels != a.pixels || b.band != a.band ||
      model_.triangles != prepared.model_.triangles ||
      model_.appearance.mean.size() != prepared.model_.appearance.mean.size() ||
      model_.appearance.modes.cols() != prepared.model_.appearance.modes.cols() ||
      model_.coarse_levels.size() != prepared.model_.coarse_levels.size())
    throw Error("FitModel::forCamera: the model has another frame or appearance");
  for (size_t level = 0; level < coarse_.size(); ++level) {
    std::shared_ptr<FitModel> coarse(
        new FitModel(*prepared.coarse_[level], levelModel(model_, static_cast<int>(level))));
    coarse->image_blur_ = model_.coarse_levels[level].image_blur;
    coarse_[level] = std::move(coarse);
  }
}

std::shared_ptr<const FitModel> FitModel::forCamera(Model model) const {
  return std::shared_ptr<const FitModel>(new FitModel(*this, std::move(model)));
}

void FitModel::whitenAppearance(PixelNoise noise) {
  const AppearanceModel& a = model_.appearance;
  const int m = static_cast<int>(a.modes.cols()), M = m + 2;
  appearance_variances_ = Eigen::VectorXd::Zero(M);
  appearance_variances_.head(m) = a.variances;
  if (noise != PixelNoise::kPerSample || mad_scale_.size() != sampleCount()) return;
  // sigma_i from the training fits' Talwar thresholds (proportional to each sample's residual
  // scale), floored at their median: the training fits are of faces the model was built from,
  // whose residuals understate a new face's where the model explains its own textures well, so
  // the weights only discount the samples that vary more than the typical one (IMM's unseen
  // persons with --band 0.05: 76.7 % within 7.5 px with this floor, 75.6 % at half the median;
  // the demo's faces 77 % either way). Weights 1 / sigma_i^2, scaled to a mean of one so that
  // the data term keeps its size against the prior.
  std::vector<float> sorted(mad_scale_.data(), mad_scale_.data() + mad_scale_.size());
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double floor = sorted[sorted.size() / 2];
  if (!(floor > 0)) return;
  const Eigen::ArrayXd sigma2 = mad_scale_.cast<double>().array().max(floor).square();
  Eigen::ArrayXd w = sigma2.inverse();
  w /= w.mean();
  // The prior's sigma^2 is the uniform model's mean residual variance; whitened, each sample's
  // residual variance is w_i sigma_i^2 (in the thresholds' units, so only the ratio counts).
  noise_variance_factor_ = (w * sigma2).mean() / sigma2.mean();
  const Eigen::VectorXd s = w.sqrt().matrix();
  // S [modes, gain, offset] = Q R with Q orthonormal (R from the Cholesky factor of its Gram
  // matrix); the prior precision P on the model's lambda becomes R^-T P R^-1 on R lambda, and
  // its eigenvectors U make it diagonal again: basis Q U, lambda_fit = U^T R lambda_model.
  const Eigen::MatrixXd B = s.asDiagonal() * basis_.cast<double>();
  const Eigen::MatrixXd R = Eigen::LLT<Eigen::MatrixXd>(B.transpose() * B).matrixU();
  const Eigen::MatrixXd R_inv =
      R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(M, M));
  Eigen::VectorXd precision = Eigen::VectorXd::Zero(M);
  for (int i = 0; i < m; ++i)
    if (a.variances[i] > 0) precision[i] = 1.0 / a.variances[i];
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(R_inv.transpose() *
                                                           precision.asDiagonal() * R_inv);
  const Eigen::MatrixXd& U = eig.eigenvectors();
  const double largest = eig.eigenvalues().maxCoeff();
  for (int k = 0; k < M; ++k) {
    const double d = eig.eigenvalues()[k];
    appearance_variances_[k] = d > 1e-12 * largest ? 1.0 / d : 0.0;
  }
  basis_ = (B * (R_inv * U)).cast<float>();
  lambda_from_model_ = U.transpose() * R;
  lambda_to_model_ = R_inv * U;
  mean_.array() *= s.cast<float>().array();
  if (mad_scale_.size()) mad_scale_.array() *= s.cast<float>().array();
  sample_scale_ = s.cast<float>();
}

Eigen::VectorXd FitModel::lambdaToModel(const Eigen::VectorXd& lambda) const {
  if (lambda_to_model_.size() == 0 || lambda.size() != lambda_to_model_.cols()) return lambda;
  return lambda_to_model_ * lambda;
}

Eigen::VectorXd FitModel::lambdaFromModel(const Eigen::VectorXd& lambda) const {
  if (lambda_from_model_.size() == 0 || lambda.size() != lambda_from_model_.cols()) return lambda;
  return lambda_from_model_ * lambda;
}

const FitModel::WarpJacobian2d& FitModel::warpJacobian2d() const {
  std::call_once(lazy_->warp_jacobian_once, [this] {
    if (!model_.is2d()) throw Error("the 2D warp Jacobian exists for 2D models only");
    const ShapeModel2D& pdm = model_.pdm2d;
    const int v = pdm.vertexCount(), P = 4 + pdm.modeCount(), N = frame_.pixelCount();
    // Frame pixels moved per unit of r: the frame holds s0 at the base mesh scale.
    Eigen::MatrixXd S(2 * v, P);
    S << pdm.similarity, pdm.phi;
    const Eigen::MatrixXf Sf = (frameScale() * S).cast<float>();
    lazy_->warp_jacobian.dx.setZero(sampleCount(), P);
    lazy_->warp_jacobian.dy.setZero(sampleCount(), P);
    for (int i = 0; i < N; ++i) {
      const Eigen::Vector3i& t = frame_.triangles[frame_.pixel_triangle[i]];
      for (int j = 0; j < 3; ++j) {
        const float w = static_cast<float>(frame_.weights(j, i));
        lazy_->warp_jacobian.dx.row(i) += w * Sf.row(t[j]);
        lazy_->warp_jacobian.dy.row(i) += w * Sf.row(v + t[j]);
      }
    }
    for (int c = 1; c < channelCount(); ++c) {  // every channel of a pixel moves alike
      lazy_->warp_jacobian.dx.middleRows(static_cast<Eigen::Index>(c) * N, N) =
          lazy_->warp_jacobian.dx.topRows(N);
      lazy_->warp_jacobian.dy.middleRows(static_cast<Eigen::Index>(c) * N, N) =
          lazy_->warp_jacobian.dy.topRows(N);
    }
  });
  return lazy_->warp_jacobian;
}

const FitModel::ProjectOut2d& FitModel::projectOut2d() const {
  std::call_once(lazy_->project_out_once, [this] {
    if (!model_.is2d()) throw Error("project-out terms exist for 2D models only");
    RowMatrixXf sd = steepestDescent2d(*this, mean_gradient_);
    sd -= basis_ * (basis_.transpose() * sd).eval();  // the basis is orthonormal
    lazy_->project_out.hessian = (sd.transpose() * sd).cast<double>();
    lazy_->project_out.sd = std::move(sd);
  });
  return lazy_->project_out;
}

const RowMatrixXf& FitModel::triangleCoupling() const {
  std::call_once(lazy_->coupling_once, [this] {
    const int n = pixelCount(), M = appearanceCount();
    const int T = static_cast<int>(frame_.triangles.size());
    // Gradients of A0 and of every basis image, frame pixels.
    std::vector<Eigen::Matrix2Xf> grads;
    grads.push_back(mean_gradient_);
    for (int i = 0; i < M; ++i) grads.push_back(gradient_(basis_.col(i)));
    // Per triangle, its samples in every channel (the sums run over channels too).
    std::vector<std::vector<int>> pixels_of(T);
    for (int c = 0; c < channelCount(); ++c)
      for (int i = 0; i < n; ++i) pixels_of[frame_.pixel_triangle[i]].push_back(c * n + i);
    lazy_->coupling.setZero(static_cast<Eigen::Index>(T) * 6 * M, M + 1);
    // Per triangle, slot and axis, one small GEMM: (pixels x images)^T (pixels x basis).
    for (int t = 0; t < T; ++t) {
      const std::vector<int>& px = pixels_of[t];
      const int c = static_cast<int>(px.size());
      if (c == 0) continue;
      RowMatrixXf rows(c, M);
      for (int k = 0; k < c; ++k) rows.row(k) = basis_.row(px[k]);
      for (int j = 0; j < 3; ++j)
        for (int e = 0; e < 2; ++e) {
          Eigen::MatrixXf g(c, M + 1);
          for (int k = 0; k < c; ++k) {
            const float w = static_cast<float>(frame_.weights(j, px[k] % n));
            for (int i = 0; i <= M; ++i) g(k, i) = w * grads[i](e, px[k]);
          }
          // Block rows of (t, j, e): entry (c, i) = sum_x w g_i(x) A_c(x).
          lazy_->coupling.middleRows(static_cast<Eigen::Index>((t * 3 + j) * 2 + e) * M, M) =
              rows.transpose() * g;
        }
    }
  });
  return lazy_->coupling;
}

const RowMatrixXf& FitModel::vertexCoupling() const {
  std::call_once(lazy_->vertex_coupling_once, [this] {
    const RowMatrixXf& tri = triangleCoupling();
    const int M = appearanceCount();
    lazy_->vertex_coupling.setZero(static_cast<Eigen::Index>(vertexCount()) * 2 * M, M + 1);
    for (size_t t = 0; t < frame_.triangles.size(); ++t)
      for (int j = 0; j < 3; ++j)
        for (int e = 0; e < 2; ++e)
          lazy_->vertex_coupling.middleRows(
              static_cast<Eigen::Index>(frame_.triangles[t][j] * 2 + e) * M, M) +=
              tri.middleRows(static_cast<Eigen::Index>((t * 3 + j) * 2 + e) * M, M);
  });
  return lazy_->vertex_coupling;
}

}  // namespace aam25d
