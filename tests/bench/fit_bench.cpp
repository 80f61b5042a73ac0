// Benchmark of the eight fitting algorithms (paper section 6.6, Table 2): milliseconds per
// iteration on synthetic models of the paper's size (n = 12 shape modes, m = 79 eigenfaces, a base
// mesh of about 69K pixels) and of a 20K-pixel mesh, single-threaded and on all cores; the one-time
// precomputation (Fitter construction, ESFA coupling); each algorithm's ratio to SFA measured in
// the same run beside the paper's MATLAB times; and a per-stage breakdown of one iteration from a
// timed copy of Fitter::fit's loop (checked against the real fit's parameters).
//
//   aam25d-bench-fit              69K and 20K pixels, 7 repetitions of 10 iterations
//   aam25d-bench-fit --quick      20K only, 3 repetitions (CI smoke)
//   aam25d-bench-fit [--sizes 69000,20000] [--reps R] [--iterations I] [--threads 1,0]
//                    [--bound-ms B] [--no-profile]
// Every fit runs with epsilon = 0 and a fixed iteration count, so ms/iteration = time / iterations
// (per-fit setup and the final evaluation included). Exits non-zero when ESFA at the paper's size
// (a run with ~69K pixels), single-threaded, takes more than --bound-ms (default 5; 0: no bound)
// per iteration; --quick measures no such size and checks no bound.
//
// The machines are noisy: quote ratios from one run. OpenMP makes the numbers load-sensitive:
// threads = 0 runs a thread team per parallel loop, and the fitter, built with OpenMP, lets Eigen
// parallelise its larger matrix products even at threads = 1; on an oversubscribed machine both
// wait on descheduled threads (compare a run under OMP_NUM_THREADS=1).
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "builder/base_mesh.h"
#include "builder/texture_pca.h"
#include "common/error.h"
#include "common/model_file.h"
#include "common/texture_frame.h"
#include "common/version.h"
#include "common/warp.h"
#include "common/warp_jacobian.h"
#include "datasets/model_render.h"
#include "datasets/synthetic_face.h"
#include "datasets/synthetic_render.h"
#include "fitter/fit_model.h"
#include "fitter/fitter.h"
#include "fitter/normal_equations.h"
#include "fitter/pose.h"
#include "fitter/robust_weights.h"

namespace aam25d {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

constexpr int kShapeModes = 12;       // n of the paper's model
constexpr int kAppearanceModes = 79;  // m of the paper's model

const Algorithm kAlgorithms[] = {Algorithm::kSfa,   Algorithm::kNfa,  Algorithm::kEsfa,
                                 Algorithm::kEnfa,  Algorithm::kRsfa, Algorithm::kRnfa,
                                 Algorithm::kErsfa, Algorithm::kErnfa};

// Table 2 of the paper (MATLAB, 3 GHz i7, 68970 pixels): ms per iteration; 0 = not reported.
double paperMs(Algorithm a) {
  switch (a) {
    case Algorithm::kNfa:
      return 1780;
    case Algorithm::kEnfa:
      return 760;
    case Algorithm::kSfa:
      return 1820;
    case Algorithm::kEsfa:
      return 780;
    default:
      return 0;
  }
}

// ---------------------------------------------------------------------------------------------
// The synthetic model: the canonical face's 68 landmarks, 12 smooth shape modes (the synthetic
// face model's deformations at the landmarks, made orthogonal to rigid motion and orthonormal),
// a 640x480 camera with mild distortion and the face about 69K camera pixels large, the Delaunay
// base mesh laid out at `target_pixels`, A0 from the procedural face texture, 79 orthonormal
// smooth random eigen-images and the orthonormalised gain/offset images.

Model makeBenchModel(const TexturedMesh& mesh, int target_pixels, unsigned seed) {
  const std::vector<int> lm = ibug68LandmarkVertices();
  const int v = static_cast<int>(lm.size()), V = static_cast<int>(mesh.vertices.cols());
  const SyntheticFaceModel face = makeSyntheticFaceModel(mesh, seed, kShapeModes);

  // Restrict to the landmark rows; P's columns carry their standard deviations.
  Eigen::VectorXd s0(3 * v);
  Eigen::MatrixXd P(3 * v, kShapeModes);
  for (int d = 0; d < 3; ++d)
    for (int k = 0; k < v; ++k) {
      s0[d * v + k] = face.mean[d * V + lm[k]];
      P.row(d * v + k) = face.modes.row(d * V + lm[k]).cwiseProduct(face.stddev.transpose());
    }
  for (int d = 0; d < 3; ++d) s0.segment(d * v, v).array() -= s0.segment(d * v, v).mean();
  // Rigid motions of the mean (3 translations, 3 infinitesimal rotations) come first in the QR,
  // so the shape modes are orthogonal to them.
  Eigen::MatrixXd X(3 * v, 6 + kShapeModes);
  X.setZero();
  for (int k = 0; k < v; ++k) {
    const Eigen::Vector3d p(s0[k], s0[v + k], s0[2 * v + k]);
    for (int a = 0; a < 3; ++a) {
      X(a * v + k, a) = 1;
      const Eigen::Vector3d r = Eigen::Vector3d::Unit(a).cross(p);
      for (int d = 0; d < 3; ++d) X(d * v + k, 3 + a) = r[d];
    }
  }
  X.rightCols(kShapeModes) = P;
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(X);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(X.rows(), X.cols());
  const Eigen::MatrixXd phi = Q.rightCols(kShapeModes);
  // Variance of the coefficient along each mode of P b, b ~ N(0, I); modes by falling variance.
  const Eigen::VectorXd var = (phi.transpose() * P).rowwise().squaredNorm();
  std::vector<int> order(kShapeModes);
  for (int j = 0; j < kShapeModes; ++j) order[j] = j;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return var[a] > var[b]; });

  Model model;
  model.format_version = "1.2";
  model.tool_version = kToolVersion;
  model.landmark_scheme = "ibug68";
  model.landmark_count = v;
  model.training_shapes = 40;
  model.shape_variance_kept = 0.95;
  model.pdm.s0 = s0;
  model.pdm.phi.resize(3 * v, kShapeModes);
  model.pdm.variances.resize(kShapeModes);
  for (int j = 0; j < kShapeModes; ++j) {
    model.pdm.phi.col(j) = phi.col(order[j]);
    model.pdm.variances[j] = var[order[j]];
  }

  Camera& cam = model.camera;
  cam.K << 800, 0, 319.5, 0, 800, 239.5, 0, 0, 1;
  cam.D = Eigen::VectorXd::Zero(5);
  cam.D[0] = -0.05;
  cam.width = 640;
  cam.height = 480;
  // Distance at which the projected mean covers about 69,000 camera pixels (area ~ 1/z^2).
  const double kFacePixels = 69000;
  model.base_pose.t = Eigen::Vector3d(0, 0, 600);
  for (int pass = 0; pass < 3; ++pass) {
    const std::vector<Eigen::Vector2d> s0p = projectedMesh(model, {}, model.base_pose);
    model.triangles = delaunayTriangles(s0p);
    double area = 0;
    for (const Eigen::Vector3i& t : model.triangles) {
      const Eigen::Vector2d e1 = s0p[t[1]] - s0p[t[0]], e2 = s0p[t[2]] - s0p[t[0]];
      area += 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
    }
    model.base_pose.t.z() *= std::sqrt(area / kFacePixels);
  }
  const std::vector<Eigen::Vector2d> s0p = projectedMesh(model, {}, model.base_pose);
  model.triangles = delaunayTriangles(s0p);
  model.base_mesh = layoutBaseMesh(s0p, model.triangles, 0, target_pixels);
  const TextureFrame frame = textureFrameOf(model);
  const int N = frame.pixelCount();

  // A0: the procedural face texture at the UVs interpolated over each base mesh triangle.
  const int tex_size = 512;
  cv::Mat texture;
  cv::cvtColor(makeProceduralFaceTexture(mesh, lm, tex_size, seed), texture, cv::COLOR_BGR2GRAY);
  texture.convertTo(texture, CV_32F);
  // A mean of many aligned faces is smooth: no pixel-level noise.
  cv::GaussianBlur(texture, texture, cv::Size(), 2.5);
  Eigen::Matrix2Xd uv_pixels(2, N);
  for (int i = 0; i < N; ++i) {
    const Eigen::Vector3i& t = frame.triangles[frame.pixel_triangle[i]];
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();
    for (int j = 0; j < 3; ++j) uv += frame.weights(j, i) * mesh.uv[lm[t[j]]];
    uv_pixels.col(i) = Eigen::Vector2d(uv.x() * tex_size - 0.5, (1 - uv.y()) * tex_size - 0.5);
  }
  AppearanceModel& a = model.appearance;
  a.mean = sampleBilinear(texture, uv_pixels).cast<double>();

  // m smooth random eigen-images (sums of plane waves, finer for later modes), orthonormalised.
  std::mt19937 rng(seed * 7919u + 13u);
  std::uniform_real_distribution<double> uni(0, 1);
  Eigen::MatrixXd modes(N, kAppearanceModes);
  const double fw = frame.width, fh = frame.height;
  for (int k = 0; k < kAppearanceModes; ++k) {
    double fx[4], fy[4], ph[4];
    for (int w = 0; w < 4; ++w) {
      const double f = (1.0 + 0.05 * k) * (0.5 + uni(rng)), dir = 2 * M_PI * uni(rng);
      fx[w] = 2 * M_PI * f * std::cos(dir) / fw;
      fy[w] = 2 * M_PI * f * std::sin(dir) / fh;
      ph[w] = 2 * M_PI * uni(rng);
    }
    for (int i = 0; i < N; ++i) {
      const double x = frame.pixels[i].x(), y = frame.pixels[i].y();
      double s = 0;
      for (int w = 0; w < 4; ++w) s += std::cos(fx[w] * x + fy[w] * y + ph[w]);
      modes(i, k) = s;
    }
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> aqr(modes);
  a.modes = aqr.householderQ() * Eigen::MatrixXd::Identity(N, kAppearanceModes);
  a.gain_offset = orthonormalGainOffset(a.modes, a.mean);
  // Unit-norm modes: lambda_k = sigma_k moves a pixel by sigma_k / sqrt(N) grey levels RMS.
  a.variances.resize(kAppearanceModes);
  for (int k = 0; k < kAppearanceModes; ++k) {
    const double rms_grey = 15.0 / (1.0 + 0.1 * k);
    a.variances[k] = rms_grey * rms_grey * N;
  }
  a.variance_kept = 0.95;
  a.training_textures = 200;
  validateModel(model, "benchmark model (" + std::to_string(target_pixels) + " pixels)");
  return model;
}

// A render of a known instance and a start perturbed from it (eqs. 48-49 with k = 0.3, plus a
// millimetre or two and about a degree of pose).
struct BenchImage {
  cv::Mat image;
  InitialEstimate start;
  std::vector<Eigen::Vector2d> truth_landmarks;
  double start_rms = 0;
};

BenchImage makeBenchImage(const Model& model, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  const int n = model.pdm.modeCount(), m = model.appearance.modeCount();
  ModelInstance truth;
  truth.p.resize(n);
  for (int i = 0; i < n; ++i) truth.p[i] = 0.5 * std::sqrt(model.pdm.variances[i]) * g(rng);
  truth.lambda = Eigen::VectorXd::Zero(m + 2);
  for (int i = 0; i < m; ++i)
    truth.lambda[i] = 0.5 * std::sqrt(model.appearance.variances[i]) * g(rng);
  const Eigen::Matrix3d turn = rotationFromVector(Eigen::Vector3d(0.05, 0.14, 0.02));
  truth.pose = model.base_pose * RigidTransform{turn, Eigen::Vector3d::Zero()};
  MeshRenderParams params;
  params.blur_sigma = 0.5;
  params.noise_sigma = 1.0;
  params.noise_seed = seed;
  BenchImage b;
  b.image = renderModelInstance(
      model, truth,
      makeProceduralBackground(cv::Size(model.camera.width, model.camera.height), seed), params);
  b.truth_landmarks = instanceLandmarks(model, truth);
  b.start.p = truth.p;
  for (int i = 0; i < n; ++i) b.start.p[i] += 0.3 * std::sqrt(model.pdm.variances[i]) * g(rng);
  b.start.lambda = truth.lambda;
  for (int i = 0; i < m; ++i)
    b.start.lambda[i] += 0.3 * std::sqrt(model.appearance.variances[i]) * g(rng);
  b.start.pose =
      truth.pose * RigidTransform{rotationFromVector(Eigen::Vector3d(0.01, -0.015, 0.005)),
                                  Eigen::Vector3d(1.0, -1.0, 2.0)};
  b.start_rms = pointRms(describeFit(model, b.start.p, b.start.pose).landmarks, b.truth_landmarks);
  return b;
}

// ---------------------------------------------------------------------------------------------
// A timed copy of Fitter::fit (fitter/fitter.cpp), stage by stage. Keep it in step with the
// fitter: profile() compares its final parameters with Fitter::fit's.

enum Stage {
  kSetup,
  kProject,
  kWarpPositions,
  kSample,
  kNfaProject,
  kAppearance,
  kRobust,
  kRnfa,
  kOutlierGram,
  kCost,
  kGradient,
  kJacobians,
  kVertexTerms,
  kHpp,
  kCoupling,
  kOutlierCoupling,
  kAtE,
  kSolve,
  kUpdate,
  kFinal,
  kStageCount
};

const char* const kStageNames[kStageCount] = {
    "setup: grey (+ Sobel) [per fit]",
    "pose offset + projection",
    "warp positions W(x)",
    "sample I(W(x))",
    "NFA: lambda = A'(I(W) - A0)",
    "appearance A0 + A lambda",
    "robust: visibility+threshold+w",
    "RNFA: A'WE, solve, appearance",
    "robust: A'WA outlier Gram",
    "error RMS",
    "gradient: sample/frame/copy",
    "vertex Jacobians V",
    "vertexTerms B'WB, B'WE",
    "V'(B'WB)V, V'B'WE",
    "coupling B'WA, -V'B'WA",
    "robust: outlier coupling B'A",
    "A'WE projection",
    "assemble H + LDLT solve",
    "parameter update",
    "final evaluation [per fit]",
};

class StageTimer {
 public:
  explicit StageTimer(std::vector<double>* ms) : ms_(ms), last_(Clock::now()) {}
  void lap(Stage s) {
    const Clock::time_point now = Clock::now();
    (*ms_)[s] += std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
  }

 private:
  std::vector<double>* ms_;
  Clock::time_point last_;
};

struct ProfiledFit {
  std::vector<double> stage_ms = std::vector<double>(kStageCount, 0.0);  // whole fit
  int iterations = 0;
  double outliers = 0;  // robust: summed over iterations
  Eigen::VectorXd p, lambda;
};

std::vector<char> pixelVisibility(const FitModel& fm, const std::vector<Eigen::Vector2d>& vertices,
                                  bool cull) {
  const TextureFrame& frame = fm.frame();
  std::vector<char> visible(frame.pixelCount(), 1);
  if (!cull) return visible;
  const std::vector<char> tri = visibleTriangles(frame, vertices, fm.baseOrientation());
  for (int i = 0; i < frame.pixelCount(); ++i) visible[i] = tri[frame.pixel_triangle[i]];
  return visible;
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

ProfiledFit profiledFit(const FitModel& fm, const Params& params, const cv::Mat& image,
                        const InitialEstimate& start) {
  ProfiledFit out;
  StageTimer clock(&out.stage_ms);
  const Model& model = fm.model();
  const Algorithm alg = params.algorithm;
  const bool simultaneous = isSimultaneous(alg), efficient = isEfficient(alg),
             robust = isRobust(alg);
  const int threads = params.threads;
  const cv::Mat grey = toGreyFloat(image);
  cv::Mat grad_x, grad_y;
  if (!efficient) {
    cv::Sobel(grey, grad_x, CV_32F, 1, 0, 1, 0.5);
    cv::Sobel(grey, grad_y, CV_32F, 0, 1, 1, 0.5);
  }
  const int n = fm.shapeCount(), M = fm.appearanceCount(), N = fm.pixelCount();
  Eigen::VectorXd p = start.p.size() ? start.p : Eigen::VectorXd::Zero(n);
  Eigen::VectorXd lambda = start.lambda.size() ? start.lambda : Eigen::VectorXd::Zero(M);
  RigidTransform offset = model.base_pose.inverse() * start.pose;
  const int v = model.pdm.vertexCount();
  clock.lap(kSetup);
  for (int it = 0; it < params.max_iterations; ++it) {
    // evaluate()
    const Eigen::VectorXd s_psi = poseOffsetShape(model.pdm.s0, offset);
    const Eigen::VectorXd s = pdmInstance(model.pdm, p, {}, s_psi);
    for (int k = 0; k < v; ++k)
      if (!(model.base_pose.apply(Eigen::Vector3d(s[k], s[v + k], s[2 * v + k])).z() > 1.0))
        throw Error("profiled fit: the mesh went behind the camera");
    const std::vector<Eigen::Vector2d> vertices = projectedInstance(model, p, {}, s_psi);
    clock.lap(kProject);
    const Eigen::Matrix2Xd positions = warpPositions(fm.frame(), vertices);
    clock.lap(kWarpPositions);
    int outside = 0;
    const Eigen::VectorXf warped = sampleBilinear(grey, positions, &outside);
    if (outside > params.max_outside_fraction * N)
      throw Error("profiled fit: the mesh left the image");
    clock.lap(kSample);

    if (!simultaneous && !robust) {
      lambda = basisProject(fm.basis(), warped - fm.mean(), nullptr, threads);
      clock.lap(kNfaProject);
    }
    Eigen::VectorXf appearance = appearanceInstance(fm, lambda, threads);
    Eigen::VectorXf E = appearance - warped;
    clock.lap(kAppearance);

    RobustWeights rw;
    if (robust) {
      const std::vector<char> visible = pixelVisibility(fm, vertices, params.back_face_culling);
      const bool mad = params.robust_scale == RobustScale::kModelMad;
      const float sigma = mad ? 0.f : fractionThreshold(E, visible, params.outlier_fraction);
      rw = talwarWeights(E, visible, sigma, mad ? fm.madScale() : Eigen::VectorXf());
      if (static_cast<int>(rw.outliers.size()) >= N)
        throw Error("profiled fit: no pixel within the robust threshold");
      out.outliers += rw.outliers.size();
      clock.lap(kRobust);
      if (!simultaneous) {
        const Eigen::MatrixXd HA = weightedBasisGram(fm.basis(), rw.outliers);
        clock.lap(kOutlierGram);
        const Eigen::VectorXd g = basisProject(fm.basis(), E, &rw.weights, threads);
        lambda -= solveSymmetric(HA, g);
        appearance = appearanceInstance(fm, lambda, threads);
        E = appearance - warped;
        clock.lap(kRnfa);
      }
    }
    const Eigen::VectorXf* w = robust ? &rw.weights : nullptr;
    volatile double cost = rms(E, w);
    (void)cost;
    clock.lap(kCost);

    Eigen::Matrix2Xf gradient;
    std::vector<Eigen::Matrix2f> frame_from_image;
    if (!efficient) {
      gradient.resize(2, N);
      gradient.row(0) = sampleBilinear(grad_x, positions).transpose();
      gradient.row(1) = sampleBilinear(grad_y, positions).transpose();
    } else {
      frame_from_image = frameFromImageJacobians(fm.frame(), vertices, 4 * fm.frameScale());
      gradient =
          imageGradient(fm.frame(), simultaneous ? fm.gradient()(appearance) : fm.meanGradient(),
                        frame_from_image);
    }
    clock.lap(kGradient);

    const VertexJacobians vj = vertexJacobians(model, p, {}, s_psi);
    Eigen::MatrixXd Vm(vj.dp.rows(), n + 6);
    Vm << vj.dp, vj.dq;
    clock.lap(kJacobians);
    const VertexTerms terms = vertexTerms(fm.frame(), gradient, E, w, threads);
    clock.lap(kVertexTerms);
    const Eigen::MatrixXd Hpp = Vm.transpose() * terms.BtWB * Vm;
    const Eigen::VectorXd bp = Vm.transpose() * terms.BtWE;
    clock.lap(kHpp);

    Eigen::VectorXd dpq;
    if (simultaneous) {
      Eigen::MatrixXd BtWA;
      if (efficient) {
        Eigen::VectorXf ext(M + 1);
        ext << 1.f, lambda.cast<float>();
        BtWA = couplingFromTriangles(fm.frame(), fm.triangleCoupling() * ext, frame_from_image, M);
      } else {
        BtWA = gradientBasisCoupling(fm.frame(), gradient, fm.basis(), nullptr, threads);
      }
      clock.lap(kCoupling);
      if (robust && !rw.outliers.empty())
        BtWA -= gradientBasisCoupling(fm.frame(), gradient, fm.basis(), &rw.outliers, threads);
      clock.lap(kOutlierCoupling);
      const Eigen::MatrixXd AtWA =
          robust ? weightedBasisGram(fm.basis(), rw.outliers) : Eigen::MatrixXd::Identity(M, M);
      clock.lap(kOutlierGram);
      const Eigen::MatrixXd Hpl = -Vm.transpose() * BtWA;
      clock.lap(kCoupling);
      const Eigen::VectorXd AtWE = basisProject(fm.basis(), E, w, threads);
      clock.lap(kAtE);
      Eigen::MatrixXd H(n + 6 + M, n + 6 + M);
      H << Hpp, Hpl, Hpl.transpose(), AtWA;
      Eigen::VectorXd b(n + 6 + M);
      b << bp, -AtWE;
      const Eigen::VectorXd dr = solveSymmetric(H, b);
      dpq = dr.head(n + 6);
      lambda += dr.tail(M);
      clock.lap(kSolve);
    } else {
      dpq = solveSymmetric(Hpp, bp);
      clock.lap(kSolve);
    }
    p += dpq.head(n);
    offset = foldIncrement(offset, dpq.tail<6>());
    out.iterations = it + 1;
    if (!dpq.allFinite()) throw Error("profiled fit: non-finite update");
    clock.lap(kUpdate);
    if (dpq.norm() <= params.epsilon) break;
  }
  // The final description and error, as Fitter::fit does after its loop.
  const RigidTransform pose = model.base_pose * offset;
  const FitResult d = describeFit(model, p, pose);
  const Eigen::VectorXd s_psi = poseOffsetShape(model.pdm.s0, offset);
  const Eigen::Matrix2Xd positions =
      warpPositions(fm.frame(), projectedInstance(model, p, {}, s_psi));
  const Eigen::VectorXf E =
      appearanceInstance(fm, lambda, threads) - sampleBilinear(grey, positions);
  if (robust) {
    const std::vector<char> visible =
        pixelVisibility(fm, projectedInstance(model, p, {}, s_psi), params.back_face_culling);
    const float sigma = fractionThreshold(E, visible, params.outlier_fraction);
    const RobustWeights rw = talwarWeights(E, visible, sigma, Eigen::VectorXf());
    volatile double e = rms(E, &rw.weights);
    (void)e;
  } else {
    volatile double e = rms(E, nullptr);
    (void)e;
  }
  clock.lap(kFinal);
  out.p = d.p;
  out.lambda = lambda;
  return out;
}

// ---------------------------------------------------------------------------------------------

struct Cell {  // one (size, threads, algorithm)
  std::vector<double> ms_per_it;
  int iterations = 0;
  double rms = NAN;  // landmark RMS after the fit, px
  std::string status;
};

struct SizeRun {
  int target = 0, pixels = 0, frame_w = 0, frame_h = 0;
  double model_ms = 0, construct_ms = 0, first_esfa_ms = 0, coupling_ms = 0, start_rms = 0;
  std::vector<std::vector<Cell>> cells;  // [threads index][algorithm]
  // Profile, threads = 1: per algorithm, per stage, ms per iteration (median over fits).
  std::vector<std::vector<double>> stage_ms;
  std::vector<double> profile_total, replica_dp, outliers;
};

std::vector<int> parseInts(const std::string& s) {
  std::vector<int> v;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) v.push_back(std::stoi(item));
  return v;
}

std::string threadLabel(int t) {
  // Threads = 0 means all cores: omp_get_num_procs() inside the (OpenMP) fitter library.
  return t == 0 ? "all(" + std::to_string(std::thread::hardware_concurrency()) + ")"
                : std::to_string(t);
}

SizeRun runSize(const TexturedMesh& mesh, int target, const std::vector<int>& thread_counts,
                int reps, int iterations, bool profile) {
  SizeRun run;
  run.target = target;
  Clock::time_point t0 = Clock::now();
  const Model model = makeBenchModel(mesh, target, 5);
  run.model_ms = msSince(t0);
  run.pixels = static_cast<int>(model.base_mesh.pixels.size());
  run.frame_w = model.base_mesh.width;
  run.frame_h = model.base_mesh.height;
  const BenchImage bi = makeBenchImage(model, 17);
  run.start_rms = bi.start_rms;
  std::printf(
      "\n[%d px target] model: %d base mesh pixels (%dx%d frame), v = %d, n = %d, m = %d; "
      "built in %.0f ms; start %.2f px RMS from the truth\n",
      target, run.pixels, run.frame_w, run.frame_h, model.pdm.vertexCount(), model.pdm.modeCount(),
      model.appearance.modeCount(), run.model_ms, run.start_rms);
  std::fflush(stdout);

  Params base;
  base.max_iterations = iterations;
  base.epsilon = 0;
  // One-time costs: Fitter construction (copies the model, builds the FitModel), the first ESFA
  // call (computes the coupling on first use), and the coupling alone on a second FitModel.
  base.algorithm = Algorithm::kEsfa;
  t0 = Clock::now();
  const Fitter esfa(model, base);
  run.construct_ms = msSince(t0);
  t0 = Clock::now();
  esfa.fit(bi.image, bi.start);
  run.first_esfa_ms = msSince(t0);
  {
    const FitModel other(model);
    t0 = Clock::now();
    other.triangleCoupling();
    run.coupling_ms = msSince(t0);
  }
  const std::shared_ptr<const FitModel> fm = esfa.fitModel();

  run.cells.assign(thread_counts.size(), std::vector<Cell>(8));
  for (size_t ti = 0; ti < thread_counts.size(); ++ti) {
    std::vector<Fitter> fitters;
    for (Algorithm a : kAlgorithms) {
      Params params = base;
      params.algorithm = a;
      params.threads = thread_counts[ti];
      fitters.emplace_back(fm, params);
    }
    for (int ai = 0; ai < 8; ++ai) fitters[ai].fit(bi.image, bi.start);  // warm-up
    // Round robin, so that the machine's drift hits every algorithm alike.
    for (int r = 0; r < reps; ++r)
      for (int ai = 0; ai < 8; ++ai) {
        t0 = Clock::now();
        const FitResult res = fitters[ai].fit(bi.image, bi.start);
        const double ms = msSince(t0);
        Cell& c = run.cells[ti][ai];
        c.iterations = res.iterations;
        c.ms_per_it.push_back(ms / std::max(1, res.iterations));
        c.rms = pointRms(res.landmarks, bi.truth_landmarks);
        c.status = fitStatusName(res.status);
      }
    std::printf("  threads %-7s:", threadLabel(thread_counts[ti]).c_str());
    for (int ai = 0; ai < 8; ++ai)
      std::printf(" %s %.2f", algorithmName(kAlgorithms[ai]).c_str(),
                  median(run.cells[ti][ai].ms_per_it));
    std::printf("  (ms/it)\n");
    std::fflush(stdout);
  }

  if (profile) {
    const int fits = std::max(3, reps / 2);
    run.stage_ms.assign(8, std::vector<double>(kStageCount, 0.0));
    run.profile_total.assign(8, 0.0);
    run.replica_dp.assign(8, 0.0);
    run.outliers.assign(8, 0.0);
    for (int ai = 0; ai < 8; ++ai) {
      Params params = base;
      params.algorithm = kAlgorithms[ai];
      params.threads = 1;
      std::vector<std::vector<double>> per_stage(kStageCount);
      std::vector<double> totals;
      ProfiledFit last;
      for (int f = 0; f <= fits; ++f) {
        last = profiledFit(*fm, params, bi.image, bi.start);
        if (f == 0) continue;  // warm-up
        double total = 0;
        for (int s = 0; s < kStageCount; ++s) {
          per_stage[s].push_back(last.stage_ms[s] / last.iterations);
          total += last.stage_ms[s] / last.iterations;
        }
        totals.push_back(total);
      }
      for (int s = 0; s < kStageCount; ++s) run.stage_ms[ai][s] = median(per_stage[s]);
      run.profile_total[ai] = median(totals);
      run.outliers[ai] = last.outliers / last.iterations;
      const FitResult real = Fitter(fm, params).fit(bi.image, bi.start);
      run.replica_dp[ai] = (real.p - last.p).cwiseAbs().maxCoeff() /
                           std::max(1e-12, model.pdm.variances.cwiseSqrt().minCoeff());
    }
  }
  return run;
}

int runAll(const std::vector<int>& sizes, const std::vector<int>& thread_counts, int reps,
           int iterations, bool profile, double bound_ms) {
  std::printf(
      "fitting benchmark: n = %d shape modes, m = %d eigenfaces (+ gain, offset), 68 vertices, "
      "640x480 camera; %d reps x %d iterations per cell, epsilon 0; %u hardware threads\n",
      kShapeModes, kAppearanceModes, reps, iterations, std::thread::hardware_concurrency());
  const TexturedMesh mesh = loadCanonicalFaceMesh(AAM25D_DATA_DIR "/canonical_face_model.obj");
  std::vector<SizeRun> runs;
  for (int target : sizes)
    runs.push_back(runSize(mesh, target, thread_counts, reps, iterations, profile));

  // Precomputation.
  std::printf("\n== one-time costs (ms) ==\n");
  std::printf("%8s %9s %18s %20s %18s %14s\n", "pixels", "frame", "Fitter construct",
              "first ESFA fit (I it)", "ESFA coupling only", "steady fit");
  for (const SizeRun& r : runs) {
    const double steady = median(r.cells[0][2].ms_per_it) * iterations;
    char frame[32];
    std::snprintf(frame, sizeof(frame), "%dx%d", r.frame_w, r.frame_h);
    std::printf("%8d %9s %18.1f %20.1f %18.1f %14.1f\n", r.pixels, frame, r.construct_ms,
                r.first_esfa_ms, r.coupling_ms, steady);
  }

  // ms per iteration and ratios to SFA.
  std::printf("\n== ms per iteration (median), ratio to SFA in the same run ==\n");
  std::printf("%-6s", "alg");
  for (const SizeRun& r : runs)
    for (int t : thread_counts) {
      char h[64];
      std::snprintf(h, sizeof(h), "%dpx t=%s", r.pixels, threadLabel(t).c_str());
      std::printf(" | %-21s", h);
    }
  std::printf(" | %-16s | %s\n", "paper MATLAB 69K", "rms px (1st col)");
  for (int ai = 0; ai < 8; ++ai) {
    std::printf("%-6s", algorithmName(kAlgorithms[ai]).c_str());
    for (const SizeRun& r : runs)
      for (size_t ti = 0; ti < thread_counts.size(); ++ti) {
        const double ms = median(r.cells[ti][ai].ms_per_it);
        const double sfa = median(r.cells[ti][0].ms_per_it);
        std::printf(" | %8.2f ms  x%-6.3f", ms, ms / sfa);
      }
    const double paper = paperMs(kAlgorithms[ai]);
    if (paper > 0)
      std::printf(" | %5.0f ms x%-6.3f", paper, paper / paperMs(Algorithm::kSfa));
    else
      std::printf(" | %-16s", "-");
    const Cell& c = runs[0].cells[0][ai];
    std::printf(" | %.2f (%s, %d it)\n", c.rms, c.status.c_str(), c.iterations);
  }
  std::printf(
      "(start RMS %.2f px; the rms column shows the fits do converge, not a speed figure)\n",
      runs[0].start_rms);

  if (profile) {
    for (const SizeRun& r : runs) {
      std::printf(
          "\n== stage breakdown, %d px, 1 thread: ms per iteration (median; [per fit] "
          "stages divided by %d) ==\n",
          r.pixels, iterations);
      std::printf("%-32s", "stage");
      for (Algorithm a : kAlgorithms) std::printf(" %7s", algorithmName(a).c_str());
      std::printf("\n");
      for (int s = 0; s < kStageCount; ++s) {
        std::printf("%-32s", kStageNames[s]);
        for (int ai = 0; ai < 8; ++ai) std::printf(" %7.3f", r.stage_ms[ai][s]);
        std::printf("\n");
      }
      std::printf("%-32s", "total (profiled copy)");
      for (int ai = 0; ai < 8; ++ai) std::printf(" %7.3f", r.profile_total[ai]);
      std::printf("\n%-32s", "Fitter::fit (timed above)");
      for (int ai = 0; ai < 8; ++ai) std::printf(" %7.3f", median(r.cells[0][ai].ms_per_it));
      std::printf("\n%-32s", "copy vs fit: max|dp|/sigma_min");
      for (int ai = 0; ai < 8; ++ai) std::printf(" %7.0e", r.replica_dp[ai]);
      std::printf("\n%-32s", "robust: outlier pixels per it");
      for (int ai = 0; ai < 8; ++ai) std::printf(" %7.0f", r.outliers[ai]);
      std::printf("\n");
    }
  }

  // The target: ESFA at the largest size, single-threaded.
  int status = 0;
  const SizeRun& big =
      *std::max_element(runs.begin(), runs.end(),
                        [](const SizeRun& a, const SizeRun& b) { return a.pixels < b.pixels; });
  if (big.pixels < 60000) {
    std::printf(
        "\n(the ESFA target applies at the paper's ~69K pixels, not measured in this run)\n");
    bound_ms = 0;
  }
  for (size_t ti = 0; ti < thread_counts.size(); ++ti) {
    if (thread_counts[ti] != 1) continue;
    const double esfa = median(big.cells[ti][2].ms_per_it),
                 sfa = median(big.cells[ti][0].ms_per_it);
    std::printf(
        "\nESFA / SFA at %d px, 1 thread: %.3f (%.2f / %.2f ms per iteration; paper MATLAB "
        "780 / 1820 = %.3f)\n",
        big.pixels, esfa / sfa, esfa, sfa, 780.0 / 1820.0);
    if (bound_ms > 0) {
      const bool ok = esfa <= bound_ms;
      std::printf("target ESFA <= %.1f ms per iteration single-threaded at %d px: %s (%.2f ms)\n",
                  bound_ms, big.pixels, ok ? "met" : "MISSED", esfa);
      if (!ok) status = 1;
    }
  }
  return status;
}

int benchMain(int argc, char** argv) {
  std::vector<int> sizes = {69000, 20000}, thread_counts = {1, 0};
  int reps = 7, iterations = 10;
  bool profile = true;
  double bound_ms = 5.0;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto value = [&]() -> std::string {
      if (a + 1 >= argc) throw Error(arg + " needs a value");
      return argv[++a];
    };
    if (arg == "--quick") {
      sizes = {20000};
      reps = 3;
    } else if (arg == "--sizes") {
      sizes = parseInts(value());
    } else if (arg == "--threads") {
      thread_counts = parseInts(value());
    } else if (arg == "--reps") {
      reps = std::stoi(value());
    } else if (arg == "--iterations") {
      iterations = std::stoi(value());
    } else if (arg == "--bound-ms") {
      bound_ms = std::stod(value());
    } else if (arg == "--no-profile") {
      profile = false;
    } else {
      throw Error("unknown argument '" + arg +
                  "' (use --quick, --sizes P1,P2, --threads 1,0, --reps R, --iterations I, "
                  "--bound-ms B, --no-profile)");
    }
  }
  if (sizes.empty() || thread_counts.empty() || reps < 1 || iterations < 1)
    throw Error("bad --sizes, --threads, --reps or --iterations");
  for (int s : sizes)
    if (s < 1000) throw Error("--sizes: each base mesh needs at least 1000 pixels");
  return runAll(sizes, thread_counts, reps, iterations, profile, bound_ms);
}

}  // namespace
}  // namespace aam25d

int main(int argc, char** argv) {
  try {
    return aam25d::benchMain(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aam25d-bench-fit: %s\n", e.what());
    return 1;
  }
}
