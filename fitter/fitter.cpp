#include "fitter/fitter.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/text_case.h"
#include "common/warp.h"
#include "common/warp_jacobian.h"
#include "fitter/fit_model.h"
#include "fitter/fit_outcome.h"
#include "fitter/inverse_compositional.h"
#include "fitter/normal_equations.h"
#include "fitter/parallel.h"
#include "fitter/pose.h"
#include "fitter/robust_weights.h"

namespace aam25d {
namespace {

const char* const kNames[] = {"sfa",  "nfa",   "esfa",  "enfa", "rsfa",
                              "rnfa", "ersfa", "ernfa", "po2d", "sic2d"};
constexpr int kAlgorithmCount = sizeof(kNames) / sizeof(kNames[0]);

// The state one fit iterates on (never stored in the model): shape parameters, the pose offset
// as a rigid motion of the PDM frame (s0 + s_psi = offset(s0)), appearance parameters.
struct FitState {
  Eigen::VectorXd p;
  RigidTransform offset;
  Eigen::VectorXd lambda;
};

// What one evaluation of the current parameters yields.
struct Evaluation {
  std::vector<Eigen::Vector2d> vertices;  // projected mesh
  Eigen::Matrix2Xd positions;             // W(x_p) per pixel
  Eigen::VectorXf warped;                 // I(W(x_p))
  Eigen::VectorXd s_psi;
  std::vector<double> depths;  // camera-frame z of the mesh vertices, mm
  int image_width = 0, image_height = 0;
  std::string failure;  // non-empty: the parameters are unusable (behind the camera, ...)
};

Evaluation evaluate(const FitModel& fm, const cv::Mat& grey, const FitState& st,
                    double max_outside) {
  const Model& model = fm.model();
  Evaluation ev;
  ev.image_width = grey.cols;
  ev.image_height = grey.rows;
  ev.s_psi = poseOffsetShape(model.pdm.s0, st.offset);
  if (!st.p.allFinite() || !ev.s_psi.allFinite()) {
    ev.failure = "the parameters became non-finite";
    return ev;
  }
  const Eigen::VectorXd s = pdmInstance(model.pdm, st.p, {}, ev.s_psi);
  const int v = model.pdm.vertexCount();
  for (int k = 0; k < v; ++k) {
    const Eigen::Vector3d Xc = model.base_pose.apply(Eigen::Vector3d(s[k], s[v + k], s[2 * v + k]));
    ev.depths.push_back(Xc.z());
    if (!(Xc.z() > 1.0)) {
      ev.failure = "the face mesh moved behind the camera";
      return ev;
    }
  }
  ev.vertices = projectedInstance(model, st.p, {}, ev.s_psi);
  ev.positions = warpPositions(fm.frame(), ev.vertices);
  int outside = 0;
  ev.warped = sampleBilinear(grey, ev.positions, &outside);
  if (outside > max_outside * fm.pixelCount())
    ev.failure = "the face mesh left the image (" +
                 std::to_string(100 * outside / std::max(1, fm.pixelCount())) + " % outside)";
  return ev;
}

// Per-pixel visibility of the current mesh: back-face culling (figure 5) and, optionally, the
// depth test against nearer parts of the mesh.
std::vector<char> pixelVisibility(const FitModel& fm, const Evaluation& ev, const Params& params) {
  const TextureFrame& frame = fm.frame();
  std::vector<char> visible(frame.pixelCount(), 1);
  if (!params.back_face_culling && !params.occlusion_test) return visible;
  const std::vector<char> tri = params.back_face_culling
                                    ? visibleTriangles(frame, ev.vertices, fm.baseOrientation())
                                    : std::vector<char>(frame.triangles.size(), 1);
  for (int i = 0; i < frame.pixelCount(); ++i) visible[i] = tri[frame.pixel_triangle[i]];
  if (params.occlusion_test)
    hideOccludedPixels(frame, ev.vertices, ev.depths, tri, ev.positions, 3.0, ev.image_width,
                       ev.image_height, &visible);
  return visible;
}

// rho(E) of eq. 32 over the visible pixels, sigma from the outlier fraction or the model's MAD.
RobustWeights robustWeights(const FitModel& fm, const Evaluation& ev, const Eigen::VectorXf& E,
                            const Params& params) {
  const std::vector<char> visible = pixelVisibility(fm, ev, params);
  const bool mad = params.robust_scale == RobustScale::kModelMad;
  const float sigma = mad ? 0.f : fractionThreshold(E, visible, params.outlier_fraction);
  return talwarWeights(E, visible, sigma, mad ? fm.madScale() : Eigen::VectorXf());
}

double rms(const Eigen::VectorXf& e, const Eigen::VectorXf* w) {
  double sum = 0, count = 0;
  for (Eigen::Index i = 0; i < e.size(); ++i) {
    const double wi = w ? (*w)[i] : 1.0;
    sum += wi * double(e[i]) * e[i];
    count += wi;
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

// The error a result reports for a state: RMS of the error image (over the robust weights'
// inliers for the robust methods); NFA first projects lambda for the state's geometry.
struct StateError {
  std::string failure;  // the state is unusable (see Evaluation::failure)
  double error = 0;
  double visible_fraction = 1;
};
StateError stateError(const FitModel& fm, const cv::Mat& grey, FitState* st, const Params& params) {
  const bool simultaneous = isSimultaneous(params.algorithm), robust = isRobust(params.algorithm);
  StateError out;
  const Evaluation ev = evaluate(fm, grey, *st, params.max_outside_fraction);
  if (!ev.failure.empty()) {
    out.failure = ev.failure;
    return out;
  }
  if (!simultaneous && !robust)
    st->lambda = basisProject(fm.basis(), ev.warped - fm.mean(), nullptr, params.threads);
  const Eigen::VectorXf E = appearanceInstance(fm, st->lambda, params.threads) - ev.warped;
  if (robust) {
    const RobustWeights rw = robustWeights(fm, ev, E, params);
    out.error = rms(E, &rw.weights);
    out.visible_fraction = 1.0 - double(rw.outliers.size()) / fm.pixelCount();
  } else {
    out.error = rms(E, nullptr);
  }
  return out;
}

}  // namespace

Algorithm algorithmFromName(const std::string& name) {
  const std::string lower = lowerCase(name);
  for (int i = 0; i < kAlgorithmCount; ++i)
    if (lower == kNames[i]) return static_cast<Algorithm>(i);
  throw Error("unknown algorithm '" + name + "' (expected sfa, nfa, esfa, enfa, rsfa, rnfa, " +
              "ersfa, ernfa, or for 2D models po2d, sic2d)");
}
std::string algorithmName(Algorithm a) { return kNames[static_cast<int>(a)]; }
bool is2dAlgorithm(Algorithm a) { return a == Algorithm::kPo2d || a == Algorithm::kSic2d; }
bool isSimultaneous(Algorithm a) {
  return a == Algorithm::kSic2d || a == Algorithm::kSfa || a == Algorithm::kEsfa ||
         a == Algorithm::kRsfa || a == Algorithm::kErsfa;
}
bool isEfficient(Algorithm a) {
  return a == Algorithm::kEsfa || a == Algorithm::kEnfa || a == Algorithm::kErsfa ||
         a == Algorithm::kErnfa;
}
bool isRobust(Algorithm a) {
  return a == Algorithm::kRsfa || a == Algorithm::kRnfa || a == Algorithm::kErsfa ||
         a == Algorithm::kErnfa;
}

std::string fitStatusName(FitStatus s) {
  switch (s) {
    case FitStatus::kConverged:
      return "converged";
    case FitStatus::kIterationLimit:
      return "iteration_limit";
    case FitStatus::kDiverged:
      return "diverged";
    case FitStatus::kNoFace:
      return "no_face";
  }
  return "unknown";
}

double pointRms(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  if (a.size() != b.size() || a.empty()) throw Error("pointRms: landmark counts differ");
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]).squaredNorm();
  return std::sqrt(sum / a.size());
}

FitResult describeFit(const Model& model, const Eigen::VectorXd& p, const RigidTransform& pose) {
  FitResult r;
  const RigidTransform offset = model.base_pose.inverse() * pose;
  r.p = p.size() ? p : Eigen::VectorXd::Zero(model.pdm.modeCount());
  r.q = poseVector(offset);
  r.s_psi = poseOffsetShape(model.pdm.s0, offset);
  r.landmarks = projectedInstance(model, r.p, {}, r.s_psi);
  const Eigen::VectorXd s = pdmInstance(model.pdm, r.p, {}, r.s_psi);
  const int v = model.pdm.vertexCount();
  r.shape_camera.resize(3, v);
  for (int k = 0; k < v; ++k)
    r.shape_camera.col(k) = model.base_pose.apply(Eigen::Vector3d(s[k], s[v + k], s[2 * v + k]));
  r.head_pose = headPoseOf(pose);
  return r;
}

Fitter::Fitter(Model model, Params params)
    : Fitter(std::make_shared<const FitModel>(std::move(model)), params) {}

Fitter::Fitter(std::shared_ptr<const FitModel> fit_model, Params params)
    : fit_model_(std::move(fit_model)), params_(params) {
  if (!fit_model_) throw Error("Fitter: no model");
  if (params_.max_iterations < 1 || params_.max_iterations > 10000)
    throw Error("Fitter: max_iterations must be in 1..10000");
  if (!(params_.epsilon >= 0)) throw Error("Fitter: epsilon must be >= 0");
  if (!(params_.outlier_fraction >= 0 && params_.outlier_fraction < 1))
    throw Error("Fitter: the outlier fraction must be in [0, 1)");
  if (isRobust(params_.algorithm) && params_.robust_scale == RobustScale::kModelMad &&
      fit_model_->madScale().size() == 0)
    throw Error(
        "the model holds no robust scale estimates (MAD of training fits); rebuild it "
        "with this version of aam25d-build, or use --robust-scale fraction:0.1");
  const bool model_2d = fit_model_->model().is2d();
  if (model_2d != is2dAlgorithm(params_.algorithm))
    throw Error(model_2d ? "this is a 2D AAM: fit it with po2d or sic2d, not " +
                               algorithmName(params_.algorithm)
                         : "this is a 2.5D model: " + algorithmName(params_.algorithm) +
                               " fits 2D AAMs (aam25d-build --2d) only");
}

FitResult Fitter::describe(const cv::Mat& image, const InitialEstimate& at) const {
  const FitModel& fm = *fit_model_;
  if (fm.model().is2d()) return describe2d(fm, image, at);
  const Model& model = fm.model();
  if (image.cols != model.camera.width || image.rows != model.camera.height)
    throw Error("the image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                " but the model's camera is " + std::to_string(model.camera.width) + "x" +
                std::to_string(model.camera.height));
  FitState st;
  st.p = at.p.size() ? at.p : Eigen::VectorXd::Zero(fm.shapeCount());
  if (st.p.size() != fm.shapeCount()) throw Error("describe: wrong number of shape parameters");
  st.offset = model.base_pose.inverse() * at.pose;
  FitResult r = describeFit(model, st.p, at.pose);
  const Evaluation ev = evaluate(fm, toGreyFloat(image), st, 1.0);
  r.status = FitStatus::kConverged;
  if (!ev.failure.empty()) {
    r.status = FitStatus::kDiverged;
    r.message = ev.failure;
    return r;
  }
  const Eigen::VectorXf e = ev.warped - fm.mean();
  r.lambda = basisProject(fm.basis(), e, nullptr, 1);
  r.error = rms(Eigen::VectorXf(e - fm.basis() * r.lambda.cast<float>()), nullptr);
  return r;
}

const Model& Fitter::model() const { return fit_model_->model(); }

FitResult Fitter::fit(const cv::Mat& image, const InitialEstimate& start) const {
  const FitModel& fm = *fit_model_;
  if (fm.model().is2d()) return fitInverseCompositional(fm, params_, image, start);
  const Model& model = fm.model();
  const Algorithm alg = params_.algorithm;
  const bool simultaneous = isSimultaneous(alg), efficient = isEfficient(alg),
             robust = isRobust(alg);
  const int threads = params_.threads;
  if (image.cols != model.camera.width || image.rows != model.camera.height)
    throw Error("the image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                " but the model's camera is " + std::to_string(model.camera.width) + "x" +
                std::to_string(model.camera.height));
  const cv::Mat grey = toGreyFloat(image);
  cv::Mat grad_x, grad_y;
  if (!efficient) {  // SFA/NFA: gradients of the input image, warped each iteration
    cv::Sobel(grey, grad_x, CV_32F, 1, 0, 1, 0.5);
    cv::Sobel(grey, grad_y, CV_32F, 0, 1, 1, 0.5);
  }

  const int n = fm.shapeCount(), M = fm.appearanceCount(), N = fm.pixelCount();
  FitState st;
  st.p = start.p.size() ? start.p : Eigen::VectorXd::Zero(n);
  st.lambda = start.lambda.size() ? start.lambda : Eigen::VectorXd::Zero(M);
  if (st.p.size() != n || st.lambda.size() != M)
    throw Error("the initial estimate has " + std::to_string(st.p.size()) + " shape and " +
                std::to_string(st.lambda.size()) + " appearance parameters; the model has " +
                std::to_string(n) + " and " + std::to_string(M));
  st.offset = model.base_pose.inverse() * start.pose;  // T_AAM = T0^-1 T_init (eq. 47)

  FitResult result;
  result.algorithm = alg;
  result.status = FitStatus::kIterationLimit;
  Evaluation ev;
  FitState best = st;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int it = 0; it < params_.max_iterations; ++it) {
    ev = evaluate(fm, grey, st, params_.max_outside_fraction);
    if (params_.record_iterates && !ev.vertices.empty())
      result.iterate_landmarks.push_back(ev.vertices);
    if (!ev.failure.empty()) {
      result.status = FitStatus::kDiverged;
      result.message = ev.failure;
      break;
    }
    // Error image: E = A0 + sum lambda_i A_i - I(W) (eqs. 18, 37); NFA first projects the
    // appearance out (eqs. 23, 25, 26), i.e. lambda = A^T (I(W) - A0).
    if (!simultaneous && !robust)
      st.lambda = basisProject(fm.basis(), ev.warped - fm.mean(), nullptr, threads);
    // The simultaneous methods also need A^T E; with A orthonormal it is A^T A0 + lambda -
    // A^T I(W), so both come from one pass over the basis.
    Eigen::VectorXf appearance;
    Eigen::VectorXd AtE;
    if (simultaneous && !robust)
      AtE = fm.basisDotMean() + st.lambda -
            appearanceAndProjection(fm, st.lambda, ev.warped, threads, &appearance);
    else
      appearance = appearanceInstance(fm, st.lambda, threads);
    Eigen::VectorXf E = appearance - ev.warped;

    RobustWeights rw;
    if (robust) {
      rw = robustWeights(fm, ev, E, params_);
      if (static_cast<int>(rw.outliers.size()) >= N) {
        result.status = FitStatus::kDiverged;
        result.message = "no pixel is visible and within the robust threshold";
        break;
      }
      if (!simultaneous) {
        // RNFA's robust appearance normalisation (eqs. 38-40): the weighted least-squares
        // lambda update, then the error image again.
        const Eigen::MatrixXd HA = weightedBasisGram(fm.basis(), rw.outliers);
        const Eigen::VectorXd g = basisProject(fm.basis(), E, &rw.weights, threads);
        st.lambda -= solveSymmetric(HA, g);
        appearance = appearanceInstance(fm, st.lambda, threads);
        E = appearance - ev.warped;
      }
    }
    const Eigen::VectorXf* w = robust ? &rw.weights : nullptr;
    result.cost.push_back(rms(E, w));
    if (result.cost.back() < best_cost) {
      best_cost = result.cost.back();
      best = st;
    }

    // The gradient the steepest-descent images use: the warped image gradient (SFA, NFA), the
    // gradient of the current appearance (ESFA, eq. 28-29) or of A0 (ENFA, eq. 30), the latter
    // two mapped from frame into image pixels.
    Eigen::Matrix2Xf gradient;
    std::vector<Eigen::Matrix2f> frame_from_image;
    if (!efficient) {
      gradient.resize(2, N);
      gradient.row(0) = sampleBilinear(grad_x, ev.positions).transpose();
      gradient.row(1) = sampleBilinear(grad_y, ev.positions).transpose();
    } else {
      if (params_.efficient_gradient == EfficientGradient::kWarped)
        frame_from_image = frameFromImageJacobians(fm.frame(), ev.vertices, 4 * fm.frameScale());
      else if (params_.efficient_gradient == EfficientGradient::kSimilarity)
        frame_from_image = frameFromImageSimilarity(fm.frame(), ev.vertices);
      else
        frame_from_image.assign(fm.frame().triangles.size(),
                                static_cast<float>(fm.frameScale()) * Eigen::Matrix2f::Identity());
      gradient =
          imageGradient(fm.frame(), simultaneous ? fm.gradient()(appearance) : fm.meanGradient(),
                        frame_from_image);
    }

    const VertexJacobians vj = vertexJacobians(model, st.p, {}, ev.s_psi);
    Eigen::MatrixXd V(vj.dp.rows(), n + 6);
    V << vj.dp, vj.dq;
    const VertexTerms terms = vertexTerms(fm.frame(), gradient, E, w, threads);
    const Eigen::MatrixXd Hpp = V.transpose() * terms.BtWB * V;
    const Eigen::VectorXd bp = V.transpose() * terms.BtWE;

    Eigen::VectorXd dpq;
    if (simultaneous) {
      // SD = [B V, -A] (eqs. 14, 29): H = [V'B'WBV, -V'B'WA; -A'WBV, A'WA], b = [V'B'WE; -A'WE].
      Eigen::MatrixXd BtWA;
      if (efficient) {
        Eigen::VectorXf ext(M + 1);
        ext << 1.f, st.lambda.cast<float>();
        if (params_.efficient_gradient == EfficientGradient::kWarped)
          BtWA =
              couplingFromTriangles(fm.frame(), fm.triangleCoupling() * ext, frame_from_image, M);
        else  // one Jacobian for the whole mesh
          BtWA = couplingFromVertices(fm.vertexCoupling() * ext, frame_from_image[0],
                                      fm.vertexCount(), M);
      } else {
        BtWA = gradientBasisCoupling(fm.frame(), gradient, fm.basis(), nullptr, threads);
      }
      if (robust && !rw.outliers.empty())
        BtWA -= gradientBasisCoupling(fm.frame(), gradient, fm.basis(), &rw.outliers, threads);
      const Eigen::MatrixXd AtWA =
          robust ? weightedBasisGram(fm.basis(), rw.outliers) : Eigen::MatrixXd::Identity(M, M);
      const Eigen::VectorXd AtWE = robust ? basisProject(fm.basis(), E, w, threads) : AtE;
      Eigen::MatrixXd H(n + 6 + M, n + 6 + M);
      const Eigen::MatrixXd Hpl = -V.transpose() * BtWA;
      H << Hpp, Hpl, Hpl.transpose(), AtWA;
      Eigen::VectorXd b(n + 6 + M);
      b << bp, -AtWE;
      const Eigen::VectorXd dr = solveSymmetric(H, b);
      dpq = dr.head(n + 6);
      st.lambda += dr.tail(M);
    } else {
      dpq = solveSymmetric(Hpp, bp);  // eqs. 27, 36
    }
    st.p += dpq.head(n);
    st.offset = foldIncrement(st.offset, dpq.tail<6>());
    result.iterations = it + 1;
    if (!dpq.allFinite()) {
      result.status = FitStatus::kDiverged;
      result.message = "the parameter update became non-finite";
      break;
    }
    if (dpq.norm() <= params_.epsilon) {
      result.status = FitStatus::kConverged;
      break;
    }
  }

  // Gauss-Newton does not guarantee descent (the efficient variants least of all): when the
  // last update left the error above the best iterate's, return the best iterate instead.
  StateError final_error;
  if (result.status != FitStatus::kDiverged) {
    if (params_.record_iterates)
      result.iterate_landmarks.push_back(
          projectedInstance(model, st.p, {}, poseOffsetShape(model.pdm.s0, st.offset)));
    final_error = stateError(fm, grey, &st, params_);
    if (std::isfinite(best_cost) &&
        !(final_error.failure.empty() && final_error.error <= best_cost)) {
      st = best;
      final_error = stateError(fm, grey, &st, params_);
    }
  }

  // Describe the final parameters (and their error) in the result.
  const RigidTransform pose = model.base_pose * st.offset;
  FitResult d = describeFit(model, st.p, pose);
  result.p = d.p;
  result.q = d.q;
  result.s_psi = d.s_psi;
  result.landmarks = d.landmarks;
  result.shape_camera = d.shape_camera;
  result.head_pose = d.head_pose;
  result.lambda = st.lambda;
  if (result.status != FitStatus::kDiverged) {
    if (!final_error.failure.empty()) {
      result.status = FitStatus::kDiverged;
      result.message = final_error.failure;
    } else {
      result.visible_fraction = final_error.visible_fraction;
      judgeFinalError(&result, final_error.error);
    }
  } else if (!result.cost.empty()) {
    result.error = result.cost.back();
  }
  return result;
}

}  // namespace aam25d
