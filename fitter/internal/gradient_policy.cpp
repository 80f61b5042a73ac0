#include "fitter/internal/gradient_policy.h"

#include <opencv2/imgproc.hpp>

#include "common/warp.h"
#include "fitter/algorithms.h"
#include "fitter/internal/basis_kernels.h"
#include "fitter/internal/normal_equations.h"
#include "fitter/internal/parallel.h"

namespace aam25d {
namespace {

class ImageGradient : public GradientPolicy {
 public:
  // `image`: the feature image the fit samples (every channel differentiated).
  ImageGradient(const FitModel& fm, const cv::Mat& image, int threads)
      : fm_(fm), threads_(threads) {
    cv::Sobel(image, grad_x_, CV_32F, 1, 0, 1, 0.5);
    cv::Sobel(image, grad_y_, CV_32F, 0, 1, 1, 0.5);
  }
  Gradient compute(const WarpEvaluation& ev, const Eigen::VectorXf*) const override {
    Gradient g;
    g.image.resize(2, fm_.sampleCount());
    g.image.row(0) = sampleBilinear(grad_x_, ev.positions).transpose();
    g.image.row(1) = sampleBilinear(grad_y_, ev.positions).transpose();
    if (fm_.whitened()) g.image.array().rowwise() *= fm_.sampleScale().transpose().array();
    return g;
  }
  Eigen::MatrixXd basisCoupling(const Gradient& g, const Eigen::VectorXd&) const override {
    return gradientBasisCoupling(fm_.frame(), g.image, fm_.basis(), nullptr, threads_);
  }

 private:
  const FitModel& fm_;
  int threads_;
  cv::Mat grad_x_, grad_y_;
};

// The frame maps of EfficientGradient: each returns one 2x2 map per triangle.
std::vector<Eigen::Matrix2f> warpedFrameMap(const FitModel& fm,
                                            const std::vector<Eigen::Vector2d>& vertices) {
  return frameFromImageJacobians(fm.frame(), vertices, 4 * fm.frameScale());
}
std::vector<Eigen::Matrix2f> similarityFrameMap(const FitModel& fm,
                                                const std::vector<Eigen::Vector2d>& vertices) {
  return frameFromImageSimilarity(fm.frame(), vertices);
}
std::vector<Eigen::Matrix2f> basePoseFrameMap(const FitModel& fm,
                                              const std::vector<Eigen::Vector2d>&) {
  return std::vector<Eigen::Matrix2f>(
      fm.frame().triangles.size(),
      static_cast<float>(fm.frameScale()) * Eigen::Matrix2f::Identity());
}

class AppearanceGradient : public GradientPolicy {
 public:
  AppearanceGradient(const FitModel& fm, EfficientGradient mode, int threads)
      : fm_(fm), threads_(threads) {
    per_triangle_ = mode == EfficientGradient::kWarped;
    frame_map_ = per_triangle_                            ? warpedFrameMap
                 : mode == EfficientGradient::kSimilarity ? similarityFrameMap
                                                          : basePoseFrameMap;
  }
  Gradient compute(const WarpEvaluation& ev, const Eigen::VectorXf* appearance) const override {
    Gradient g;
    g.frame_from_image = frame_map_(fm_, ev.vertices);
    g.image = imageGradient(fm_.frame(),
                            appearance ? fm_.gradient()(*appearance, threads_) : fm_.meanGradient(),
                            g.frame_from_image, threads_);
    return g;
  }
  // From the precomputed sums of the appearance gradients times the basis, contracted with
  // (1, lambda): per triangle through each triangle's map, or per vertex when one map serves all.
  Eigen::MatrixXd basisCoupling(const Gradient& g, const Eigen::VectorXd& lambda) const override {
    const int M = fm_.appearanceCount();
    Eigen::VectorXf ext(M + 1);
    ext << 1.f, lambda.cast<float>();
    const RowMatrixXf& coupling = per_triangle_ ? fm_.triangleCoupling() : fm_.vertexCoupling();
    Eigen::VectorXf contracted(coupling.rows());
    parallelChunks(threads_, static_cast<int>(coupling.rows()), [&](int, int begin, int end) {
      appearanceRows(coupling.data() + static_cast<long>(begin) * (M + 1), end - begin, M + 1,
                     nullptr, ext.data(), contracted.data() + begin);
    });
    if (per_triangle_) return couplingFromTriangles(fm_.frame(), contracted, g.frame_from_image, M);
    return couplingFromVertices(contracted, g.frame_from_image[0], fm_.vertexCount(), M);
  }

 private:
  const FitModel& fm_;
  int threads_;
  bool per_triangle_ = false;
  std::vector<Eigen::Matrix2f> (*frame_map_)(const FitModel&, const std::vector<Eigen::Vector2d>&);
};

}  // namespace

std::unique_ptr<GradientPolicy> makeGradientPolicy(const FitModel& fm, const Params& params,
                                                   const cv::Mat& features) {
  if (algorithmInfo(params.algorithm).gradient == GradientSource::kImage)
    return std::make_unique<ImageGradient>(fm, features, params.threads);
  return std::make_unique<AppearanceGradient>(fm, params.efficient_gradient, params.threads);
}

void precomputeGradientCoupling(const FitModel& fm, const Params& params) {
  if (!isEfficient(params.algorithm) || !isSimultaneous(params.algorithm)) return;
  if (params.efficient_gradient == EfficientGradient::kWarped)
    fm.triangleCoupling();
  else
    fm.vertexCoupling();
}

}  // namespace aam25d
