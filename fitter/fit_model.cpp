#include "fitter/fit_model.h"

#include "common/error.h"

namespace aam25d {

FrameGradient::FrameGradient(const TextureFrame& frame, double scale) {
  const int n = frame.pixelCount();
  x_pair_.resize(n);
  y_pair_.resize(n);
  factor_.resize(n);
  const float s = static_cast<float>(scale);
  // Central difference where both neighbours are mesh pixels, one-sided where one is, none
  // where neither is; (a, b) with derivative factor * (value[b] - value[a]).
  auto axis = [&](int self, int before, int after, Eigen::Vector2i* pair, float* factor) {
    if (before >= 0 && after >= 0) {
      *pair = {before, after};
      *factor = 0.5f * s;
    } else if (after >= 0) {
      *pair = {self, after};
      *factor = s;
    } else if (before >= 0) {
      *pair = {before, self};
      *factor = s;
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

Eigen::Matrix2Xf FrameGradient::operator()(const Eigen::VectorXf& t) const {
  const int n = static_cast<int>(factor_.size());
  if (t.size() != n) throw Error("frame gradient: texture size does not match the frame");
  Eigen::Matrix2Xf g(2, n);
  for (int i = 0; i < n; ++i) {
    g(0, i) = factor_[i].x() * (t[x_pair_[i].y()] - t[x_pair_[i].x()]);
    g(1, i) = factor_[i].y() * (t[y_pair_[i].y()] - t[y_pair_[i].x()]);
  }
  return g;
}

FitModel::FitModel(Model model) : model_(std::move(model)) {
  if (model_.appearance.empty() || model_.base_mesh.empty())
    throw Error(
        "this model has no appearance model (built with --shape-only?): it cannot be fitted");
  frame_ = textureFrameOf(model_);
  const AppearanceModel& a = model_.appearance;
  const int n = frame_.pixelCount();
  if (a.mean.size() != n) throw Error("model appearance does not match its base mesh");
  mean_ = a.mean.cast<float>();
  basis_.resize(n, a.modes.cols() + 2);
  basis_.leftCols(a.modes.cols()) = a.modes.cast<float>();
  basis_.rightCols(2) = a.gain_offset.cast<float>();
  basis_dot_mean_ = (basis_.transpose() * mean_).cast<double>();
  gradient_ = FrameGradient(frame_, model_.base_mesh.scale);
  mean_gradient_ = gradient_(mean_);
  for (const Eigen::Vector3i& t : frame_.triangles) {
    const Eigen::Vector2d e1 = frame_.vertices[t[1]] - frame_.vertices[t[0]];
    const Eigen::Vector2d e2 = frame_.vertices[t[2]] - frame_.vertices[t[0]];
    base_orientation_.push_back(e1.x() * e2.y() - e1.y() * e2.x());
  }
  if (a.robust_scale.size() == n) mad_scale_ = a.robust_scale.cast<float>();
}

const std::vector<Eigen::MatrixXd>& FitModel::efficientCoupling() const {
  std::call_once(coupling_once_, [this] {
    const int n = pixelCount(), v = vertexCount(), M = appearanceCount();
    // Gradients of A0 and of every basis image, in camera pixels.
    std::vector<Eigen::Matrix2Xf> grads;
    grads.push_back(mean_gradient_);
    for (int i = 0; i < M; ++i) grads.push_back(gradient_(basis_.col(i)));
    (void)n;
    coupling_.assign(M + 1, Eigen::MatrixXd::Zero(2 * v, M));
    // Per vertex, one small GEMM: (pixels of k x images)^T (pixels of k x basis).
    for (int k = 0; k < v; ++k) {
      const auto& px = frame_.vertex_pixels[k];
      const int c = static_cast<int>(px.size());
      if (c == 0) continue;
      Eigen::MatrixXf gx(c, M + 1), gy(c, M + 1), rows(c, M);
      for (int j = 0; j < c; ++j) {
        const int i = px[j].first;
        const float w = static_cast<float>(px[j].second);
        for (int g = 0; g <= M; ++g) {
          gx(j, g) = w * grads[g](0, i);
          gy(j, g) = w * grads[g](1, i);
        }
        rows.row(j) = basis_.row(i);
      }
      const Eigen::MatrixXd cx = (gx.transpose() * rows).cast<double>();
      const Eigen::MatrixXd cy = (gy.transpose() * rows).cast<double>();
      for (int g = 0; g <= M; ++g) {
        coupling_[g].row(2 * k) = cx.row(g);
        coupling_[g].row(2 * k + 1) = cy.row(g);
      }
    }
  });
  return coupling_;
}

}  // namespace aam25d
