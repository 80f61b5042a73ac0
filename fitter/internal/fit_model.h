#pragma once
// What fitting needs from a model, computed once and then shared read-only by every fit and
// thread: the texture frame, the appearance basis in single precision, the frame-gradient
// stencil, the gradient of A0 (ENFA) and, on first use, the coupling of the appearance
// gradients with the basis (ESFA, ERSFA).
#include <Eigen/Core>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <vector>

#include "common/features.h"
#include "common/model.h"
#include "common/texture_frame.h"
#include "fitter/internal/vertex_terms.h"
#include "fitter/types.h"

namespace aam25d {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The gradient of a texture (one value per frame pixel, or C channels of them, channel-major)
// in frame pixels, per channel: central differences between mesh pixels, one-sided at the mesh
// border. Linear, so the gradient of A0 + sum lambda_i A_i is the same combination of the
// gradients of the A_i (eq. 28).
//
// For a fit model that weighs its samples (PixelNoise::kPerSample), textures are whitened, t_w
// = s .* t, and the gradient the fit needs is s .* grad(t) (the noise model scales each
// residual, not the image's spatial structure): given `sample_scale` s, the operator takes a
// whitened texture and returns that.
class FrameGradient {
 public:
  FrameGradient() = default;
  explicit FrameGradient(const TextureFrame& frame, Eigen::VectorXf sample_scale = {});
  // The gradient of every sample, on `threads` threads (fitter/internal/parallel.h).
  Eigen::Matrix2Xf operator()(const Eigen::VectorXf& texture, int threads = 1) const;

 private:
  Eigen::VectorXf sample_scale_;
  // Per pixel: the two samples and the factor of each axis' difference (-1: none).
  std::vector<Eigen::Vector2i> x_pair_, y_pair_;
  std::vector<Eigen::Vector2f> factor_;
};

class FitModel {
 public:
  // Throws Error if the model has no appearance model. Prepares the model's coarse levels too.
  // PixelNoise::kPerSample on a model without residual scales is kUniform.
  explicit FitModel(Model model, PixelNoise noise = Params{}.pixel_noise);

  // The fitting data of `model`, this one's model for another camera (withCamera, withView:
  // the same frame and appearance, another camera, base pose and frame similarity), without
  // recomputing what depends on the frame and the appearance alone: the whitened basis, the
  // gradients, and ESFA's couplings, shared. A fresh FitModel of `model` has the same data.
  // Throws Error if `model` has another frame or appearance.
  std::shared_ptr<const FitModel> forCamera(Model model) const;

  const Model& model() const { return model_; }
  // The feature image the fit samples (common/features.h) of a level's float grey image: the
  // image itself for a grey model.
  cv::Mat featuresOf(const cv::Mat& level_grey) const {
    return featureImage(level_grey, model_.features);
  }
  const TextureFrame& frame() const { return data_->frame; }
  const PixelRuns& pixelRuns() const { return data_->pixel_runs; }  // the frame for vertexTerms
  int pixelCount() const { return data_->frame.pixelCount(); }      // N, the frame's pixels
  int channelCount() const { return model_.channelCount(); }        // C (common/features.h)
  // C x N: the length of a texture, one value per pixel and channel, channel-major.
  int sampleCount() const { return static_cast<int>(data_->mean.size()); }
  int vertexCount() const { return model_.vertexCount(); }
  int shapeCount() const { return model_.shapeModeCount(); }
  int appearanceCount() const { return static_cast<int>(data_->basis.cols()); }  // m + 2

  // With per-sample noise every texture the fit compares is whitened (s .* t, s_i proportional
  // to 1 / sigma_i): sampled images (whiten()), A0, the basis and the robust thresholds. The
  // basis is then orthonormal in the whitened space and rotated so that the prior on lambda
  // stays diagonal: its lambda are not the model file's (lambdaToModel / lambdaFromModel).
  bool whitened() const { return data_->sample_scale.size() > 0; }
  const Eigen::VectorXf& sampleScale() const { return data_->sample_scale; }  // s; empty: uniform
  void whiten(Eigen::VectorXf* samples) const {
    if (whitened()) samples->array() *= data_->sample_scale.array();
  }
  // The residual variance the MAP prior is weighed against, relative to the uniform model's.
  double noiseVarianceFactor() const { return data_->noise_variance_factor; }
  // Per appearance parameter of this basis, the prior variance (0: flat, gain and offset).
  const Eigen::VectorXd& appearanceVariances() const { return data_->appearance_variances; }
  Eigen::VectorXd lambdaToModel(const Eigen::VectorXd& lambda) const;
  Eigen::VectorXd lambdaFromModel(const Eigen::VectorXd& lambda) const;

  const Eigen::VectorXf& mean() const { return data_->mean; }  // A0
  // [A_1 .. A_m, A_{m+1}, A_{m+2}]: the modes and the orthonormalised gain and offset images.
  const RowMatrixXf& basis() const { return data_->basis; }
  const Eigen::VectorXd& basisDotMean() const { return data_->basis_dot_mean; }  // A^T A0
  const FrameGradient& gradient() const { return data_->gradient; }
  // grad A0, frame pixels.
  const Eigen::Matrix2Xf& meanGradient() const { return data_->mean_gradient; }
  double frameScale() const { return model_.base_mesh.scale; }  // frame px per camera px
  // Triangle signed areas of s0p in the frame: back-face culling compares against their sign.
  const std::vector<double>& baseOrientation() const { return data_->base_orientation; }
  // Per-sample Talwar threshold from training fits; empty when the model holds none.
  const Eigen::VectorXf& madScale() const { return data_->mad_scale; }

  // For ESFA, per triangle t, vertex slot j and frame axis e, the sums over the triangle's
  // samples x (pixels of every channel) of w_j(x) d_e A_i(x) [A_1(x) .. A_{m+2}(x)] for every
  // image A_i (i = 0 is A0):
  // column i of this (T * 6 * (m+2)) x (m+3) matrix, rows ((t * 3 + j) * 2 + e) * (m+2) + c.
  // Contracted with (1, lambda) it gives the same sums for grad A(lambda), which the fitter maps
  // into image pixels triangle by triangle. Computed on first call (thread-safe).
  const RowMatrixXf& triangleCoupling() const;
  // The same summed over the triangles of each vertex k, rows ((k * 2 + e) * (m+2)) + c: enough
  // when one Jacobian maps every triangle (the similarity and base-pose gradients), and a
  // quarter of the size, so the per-iteration contraction reads a quarter of the memory.
  const RowMatrixXf& vertexCoupling() const;

  // 2D models, PO 2D: the steepest-descent images of A0 with the appearance basis projected out
  // (N x (4 + n)) and their Hessian; constant, computed on first call (thread-safe).
  struct ProjectOut2d {
    RowMatrixXf sd;
    Eigen::MatrixXd hessian;
  };
  const ProjectOut2d& projectOut2d() const;
  // 2D models: dW/dr at r = 0 per sample, the x and the y components (C N x (4 + n) each, frame
  // pixels per unit of r, the same for every channel of a pixel); constant, computed on first
  // call (thread-safe).
  struct WarpJacobian2d {
    RowMatrixXf dx, dy;
  };
  const WarpJacobian2d& warpJacobian2d() const;
  // 2D models: for each vertex, the triangles that use it (the composition averages over them).
  const std::vector<std::vector<int>>& vertexTriangles() const { return data_->vertex_triangles; }

  // The coarse-to-fine fit's coarser levels (Model::coarse_levels), coarsest first: each the
  // fitting data of levelModel(model, i) (common/model_levels.h); empty for a one-level model.
  const std::vector<std::shared_ptr<const FitModel>>& coarseLevels() const { return coarse_; }
  // The Gaussian sigma (camera pixels) this level's images are smoothed by (0 at the finest).
  double imageBlur() const { return image_blur_; }

 private:
  // What depends on the frame and the appearance alone: shared, not copied, by the fitting data
  // of the same model for every camera (forCamera). Written while the first is constructed; the
  // lazy members once each, on first use (std::call_once).
  struct FrameData {
    Eigen::VectorXf sample_scale;
    double noise_variance_factor = 1.0;
    Eigen::VectorXd appearance_variances;
    Eigen::MatrixXd lambda_to_model, lambda_from_model;  // empty: identity
    TextureFrame frame;
    PixelRuns pixel_runs;
    Eigen::VectorXf mean;
    RowMatrixXf basis;
    Eigen::VectorXd basis_dot_mean;
    FrameGradient gradient;
    Eigen::Matrix2Xf mean_gradient;
    std::vector<double> base_orientation;
    Eigen::VectorXf mad_scale;
    std::vector<std::vector<int>> vertex_triangles;
    std::once_flag coupling_once;
    RowMatrixXf coupling;
    std::once_flag vertex_coupling_once;
    RowMatrixXf vertex_coupling;
    std::once_flag warp_jacobian_once;
    WarpJacobian2d warp_jacobian;
    std::once_flag project_out_once;
    ProjectOut2d project_out;
  };

  // forCamera: the frame data shared, the coarse levels' too.
  FitModel(const FitModel& prepared, Model model);
  void whitenAppearance(PixelNoise noise);

  Model model_;
  std::vector<std::shared_ptr<const FitModel>> coarse_;
  double image_blur_ = 0;  // per camera: a level's blur is in its camera's pixels
  std::shared_ptr<FrameData> data_ = std::make_shared<FrameData>();
};

}  // namespace aam25d
