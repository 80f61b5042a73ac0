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
  FrameData& d = *data_;
  d.frame = textureFrameOf(model_);
  d.pixel_runs = pixelRunsOf(d.frame);
  const AppearanceModel& a = model_.appearance;
  const int n = d.frame.pixelCount() * model_.channelCount();
  if (a.mean.size() != n) throw Error("model appearance does not match its base mesh");
  d.mean = a.mean.cast<float>();
  d.basis.resize(n, a.modes.cols() + 2);
  d.basis.leftCols(a.modes.cols()) = a.modes.cast<float>();
  d.basis.rightCols(2) = a.gain_offset.cast<float>();
  if (a.robust_scale.size() == n) d.mad_scale = a.robust_scale.cast<float>();
  whitenAppearance(noise);
  d.basis_dot_mean = (d.basis.transpose() * d.mean).cast<double>();
  d.gradient = FrameGradient(d.frame, d.sample_scale);
  d.mean_gradient = d.gradient(d.mean);
  for (const Eigen::Vector3i& t : d.frame.triangles) {
    const Eigen::Vector2d e1 = d.frame.vertices[t[1]] - d.frame.vertices[t[0]];
    const Eigen::Vector2d e2 = d.frame.vertices[t[2]] - d.frame.vertices[t[0]];
    d.base_orientation.push_back(e1.x() * e2.y() - e1.y() * e2.x());
  }
  d.vertex_triangles.resize(model_.vertexCount());
  for (size_t t = 0; t < d.frame.triangles.size(); ++t)
    for (int j = 0; j < 3; ++j)
      d.vertex_triangles[d.frame.triangles[t][j]].push_back(static_cast<int>(t));
  for (int level = 0; level + 1 < levelCount(model_); ++level) {
    auto coarse = std::make_shared<FitModel>(levelModel(model_, level), noise);
    coarse->image_blur_ = model_.coarse_levels[level].image_blur;
    coarse_.push_back(std::move(coarse));
  }
}

FitModel::FitModel(const FitModel& prepared, Model model)
    : model_(std::move(model)),
      coarse_(prepared.coarse_),
      image_blur_(prepared.image_blur_),
      data_(prepared.data_) {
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
  FrameData& d = *data_;
  const AppearanceModel& a = model_.appearance;
  const int m = static_cast<int>(a.modes.cols()), M = m + 2;
  d.appearance_variances = Eigen::VectorXd::Zero(M);
  d.appearance_variances.head(m) = a.variances;
  if (noise != PixelNoise::kPerSample || d.mad_scale.size() != sampleCount()) return;
  // sigma_i from the training fits' Talwar thresholds (proportional to each sample's residual
  // scale), floored at their median: the training fits are of faces the model was built from,
  // whose residuals understate a new face's where the model explains its own textures well, so
  // the weights only discount the samples that vary more than the typical one (IMM's unseen
  // persons with --band 0.05: 76.7 % within 7.5 px with this floor, 75.6 % at half the median;
  // the demo's faces 77 % either way). Weights 1 / sigma_i^2, scaled to a mean of one so that
  // the data term keeps its size against the prior.
  std::vector<float> sorted(d.mad_scale.data(), d.mad_scale.data() + d.mad_scale.size());
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double floor = sorted[sorted.size() / 2];
  if (!(floor > 0)) return;
  const Eigen::ArrayXd sigma2 = d.mad_scale.cast<double>().array().max(floor).square();
  Eigen::ArrayXd w = sigma2.inverse();
  w /= w.mean();
  // The prior's sigma^2 is the uniform model's mean residual variance; whitened, each sample's
  // residual variance is w_i sigma_i^2 (in the thresholds' units, so only the ratio counts).
  d.noise_variance_factor = (w * sigma2).mean() / sigma2.mean();
  const Eigen::VectorXd s = w.sqrt().matrix();
  // S [modes, gain, offset] = Q R with Q orthonormal (R from the Cholesky factor of its Gram
  // matrix); the prior precision P on the model's lambda becomes R^-T P R^-1 on R lambda, and
  // its eigenvectors U make it diagonal again: basis Q U, lambda_fit = U^T R lambda_model.
  const Eigen::MatrixXd B = s.asDiagonal() * d.basis.cast<double>();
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
    const double e = eig.eigenvalues()[k];
    d.appearance_variances[k] = e > 1e-12 * largest ? 1.0 / e : 0.0;
  }
  d.basis = (B * (R_inv * U)).cast<float>();
  d.lambda_from_model = U.transpose() * R;
  d.lambda_to_model = R_inv * U;
  d.mean.array() *= s.cast<float>().array();
  if (d.mad_scale.size()) d.mad_scale.array() *= s.cast<float>().array();
  d.sample_scale = s.cast<float>();
}

Eigen::VectorXd FitModel::lambdaToModel(const Eigen::VectorXd& lambda) const {
  if (data_->lambda_to_model.size() == 0 || lambda.size() != data_->lambda_to_model.cols())
    return lambda;
  return data_->lambda_to_model * lambda;
}

Eigen::VectorXd FitModel::lambdaFromModel(const Eigen::VectorXd& lambda) const {
  if (data_->lambda_from_model.size() == 0 || lambda.size() != data_->lambda_from_model.cols())
    return lambda;
  return data_->lambda_from_model * lambda;
}

const FitModel::WarpJacobian2d& FitModel::warpJacobian2d() const {
  std::call_once(data_->warp_jacobian_once, [this] {
    if (!model_.is2d()) throw Error("the 2D warp Jacobian exists for 2D models only");
    const ShapeModel2D& pdm = model_.pdm2d;
    const int v = pdm.vertexCount(), P = 4 + pdm.modeCount(), N = data_->frame.pixelCount();
    // Frame pixels moved per unit of r: the frame holds s0 at the base mesh scale.
    Eigen::MatrixXd S(2 * v, P);
    S << pdm.similarity, pdm.phi;
    const Eigen::MatrixXf Sf = (frameScale() * S).cast<float>();
    data_->warp_jacobian.dx.setZero(sampleCount(), P);
    data_->warp_jacobian.dy.setZero(sampleCount(), P);
    for (int i = 0; i < N; ++i) {
      const Eigen::Vector3i& t = data_->frame.triangles[data_->frame.pixel_triangle[i]];
      for (int j = 0; j < 3; ++j) {
        const float w = static_cast<float>(data_->frame.weights(j, i));
        data_->warp_jacobian.dx.row(i) += w * Sf.row(t[j]);
        data_->warp_jacobian.dy.row(i) += w * Sf.row(v + t[j]);
      }
    }
    for (int c = 1; c < channelCount(); ++c) {  // every channel of a pixel moves alike
      data_->warp_jacobian.dx.middleRows(static_cast<Eigen::Index>(c) * N, N) =
          data_->warp_jacobian.dx.topRows(N);
      data_->warp_jacobian.dy.middleRows(static_cast<Eigen::Index>(c) * N, N) =
          data_->warp_jacobian.dy.topRows(N);
    }
  });
  return data_->warp_jacobian;
}

const FitModel::ProjectOut2d& FitModel::projectOut2d() const {
  std::call_once(data_->project_out_once, [this] {
    if (!model_.is2d()) throw Error("project-out terms exist for 2D models only");
    RowMatrixXf sd = steepestDescent2d(*this, data_->mean_gradient);
    sd -= data_->basis * (data_->basis.transpose() * sd).eval();  // the basis is orthonormal
    data_->project_out.hessian = (sd.transpose() * sd).cast<double>();
    data_->project_out.sd = std::move(sd);
  });
  return data_->project_out;
}

const RowMatrixXf& FitModel::triangleCoupling() const {
  std::call_once(data_->coupling_once, [this] {
    const int n = pixelCount(), M = appearanceCount();
    const int T = static_cast<int>(data_->frame.triangles.size());
    // Gradients of A0 and of every basis image, frame pixels.
    std::vector<Eigen::Matrix2Xf> grads;
    grads.push_back(data_->mean_gradient);
    for (int i = 0; i < M; ++i) grads.push_back(data_->gradient(data_->basis.col(i)));
    // Per triangle, its samples in every channel (the sums run over channels too).
    std::vector<std::vector<int>> pixels_of(T);
    for (int c = 0; c < channelCount(); ++c)
      for (int i = 0; i < n; ++i) pixels_of[data_->frame.pixel_triangle[i]].push_back(c * n + i);
    data_->coupling.setZero(static_cast<Eigen::Index>(T) * 6 * M, M + 1);
    // Per triangle, slot and axis, one small GEMM: (pixels x images)^T (pixels x basis).
    for (int t = 0; t < T; ++t) {
      const std::vector<int>& px = pixels_of[t];
      const int c = static_cast<int>(px.size());
      if (c == 0) continue;
      RowMatrixXf rows(c, M);
      for (int k = 0; k < c; ++k) rows.row(k) = data_->basis.row(px[k]);
      for (int j = 0; j < 3; ++j)
        for (int e = 0; e < 2; ++e) {
          Eigen::MatrixXf g(c, M + 1);
          for (int k = 0; k < c; ++k) {
            const float w = static_cast<float>(data_->frame.weights(j, px[k] % n));
            for (int i = 0; i <= M; ++i) g(k, i) = w * grads[i](e, px[k]);
          }
          // Block rows of (t, j, e): entry (c, i) = sum_x w g_i(x) A_c(x).
          data_->coupling.middleRows(static_cast<Eigen::Index>((t * 3 + j) * 2 + e) * M, M) =
              rows.transpose() * g;
        }
    }
  });
  return data_->coupling;
}

const RowMatrixXf& FitModel::vertexCoupling() const {
  std::call_once(data_->vertex_coupling_once, [this] {
    const RowMatrixXf& tri = triangleCoupling();
    const int M = appearanceCount();
    data_->vertex_coupling.setZero(static_cast<Eigen::Index>(vertexCount()) * 2 * M, M + 1);
    for (size_t t = 0; t < data_->frame.triangles.size(); ++t)
      for (int j = 0; j < 3; ++j)
        for (int e = 0; e < 2; ++e)
          data_->vertex_coupling.middleRows(
              static_cast<Eigen::Index>(data_->frame.triangles[t][j] * 2 + e) * M, M) +=
              tri.middleRows(static_cast<Eigen::Index>((t * 3 + j) * 2 + e) * M, M);
  });
  return data_->vertex_coupling;
}

}  // namespace aam25d
