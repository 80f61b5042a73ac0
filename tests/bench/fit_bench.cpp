// Benchmark of the eight fitting algorithms, the 2D AAM baselines PO 2D and SIC 2D and the combined
// 2D+3D AAM (PO 2D+3D, SIC 2D+3D; paper
// section 6.6, Table 2): milliseconds per
// iteration on synthetic models of the paper's size (n = 12 shape modes, m = 79 eigenfaces, a base
// mesh of about 69K pixels) and of a 20K-pixel mesh, single-threaded and on all cores; the one-time
// precomputation (Fitter construction, ESFA coupling); and each algorithm's ratio to SFA measured
// in the same run beside the paper's MATLAB times.
//
//   aam25d-bench-fit              69K and 20K pixels, 7 repetitions of 10 iterations
//   aam25d-bench-fit --quick      20K only, 3 repetitions (CI smoke)
//   aam25d-bench-fit [--sizes 69000,20000] [--reps R] [--iterations I] [--threads 1,0]
//                    [--bound-ms B] [--csv FILE] [--features igo,dsift|none]
//                    [--multiview P1,...|none]
// --features (default igo,dsift; --quick: igo): the same per feature type (common/features.h)
// for the algorithms a tracker uses (ESFA, ENFA, SFA), each ratio to grey ESFA in the same run,
// and the feature image's own time per 640x480 frame on one and two OpenCV threads.
// --multiview (default 25000, the default model's finest level; --quick: 20000): ESFA fitted to
// 1, 2 and 3 views of a rig at once (fitter/multiview_fitter.h), each ratio to the one-view fit.
// Last, ESFA and SFA with the model's sliding contour (common/contour_slide.h) against the fixed
// contour, per size. Beside every algorithm, the memory floor of the same sizes and threads
// (memory_floor.h: one fused pass, the warp, the vertex terms), measured in the same run, and
// each algorithm's ratio to it.
// Every fit runs with epsilon = 0, no stall stop and a fixed iteration count, so ms/iteration =
// time / iterations (per-fit setup and the final evaluation included). Exits non-zero when ESFA at
// the paper's size (a run with ~69K pixels), single-threaded, takes more than --bound-ms (default
// 5; 0: no bound) per iteration; --quick measures no such size and checks no bound.
//
// The machines are noisy: quote ratios from one run. OpenMP makes the numbers load-sensitive:
// threads = 0 runs a thread team per parallel loop (Params::threads is the fit's only parallelism;
// the fitter builds with EIGEN_DONT_PARALLELIZE), and on an oversubscribed machine the team waits
// on descheduled threads (compare a run under OMP_NUM_THREADS=1).
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "builder/base_mesh.h"
#include "builder/shape_model_2d.h"
#include "builder/texture_pca.h"
#include "common/contour_slide.h"
#include "common/error.h"
#include "common/features.h"
#include "common/model_file.h"
#include "common/statistics.h"
#include "common/texture_frame.h"
#include "common/version.h"
#include "common/warp.h"
#include "datasets/experiment_measures.h"
#include "datasets/model_render.h"
#include "datasets/synthetic_face.h"
#include "datasets/synthetic_render.h"
#include "fitter/camera_rescale.h"
#include "fitter/fitter.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/fitter_internals.h"
#include "fitter/internal/pose.h"
#include "fitter/internal/shape2d.h"
#include "fitter/multiview_fitter.h"
#include "memory_floor.h"

namespace aam25d {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

constexpr int kShapeModes = 12;       // n of the paper's model
constexpr int kAppearanceModes = 79;  // m of the paper's model

// Every algorithm of the table, in its order (SFA first: the ratios are to it).
const std::vector<Algorithm> kAlgorithms = [] {
  std::vector<Algorithm> out;
  for (const AlgorithmInfo& row : algorithmTable()) out.push_back(row.id);
  return out;
}();
const int kAlgorithmCount = static_cast<int>(kAlgorithms.size());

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
    case Algorithm::kPo2d:
      return 310;
    case Algorithm::kSic2d:
      return 460;
    case Algorithm::kPo2d3d:
      return 340;
    case Algorithm::kSic2d3d:
      return 550;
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

void addBenchAppearance(Model& model, const TexturedMesh& mesh, unsigned seed);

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
  addBenchAppearance(model, mesh, seed);
  validateModel(model, "benchmark model (" + std::to_string(target_pixels) + " pixels)");
  return model;
}

// m smooth random eigen-images over `channels` channels of the frame (channel-major, each a sum
// of plane waves, finer for later modes), orthonormalised.
Eigen::MatrixXd smoothRandomModes(const TextureFrame& frame, int channels, unsigned seed) {
  std::mt19937 rng(seed * 7919u + 13u);
  std::uniform_real_distribution<double> uni(0, 1);
  const int N = frame.pixelCount();
  Eigen::MatrixXd modes(static_cast<Eigen::Index>(channels) * N, kAppearanceModes);
  const double fw = frame.width, fh = frame.height;
  for (int k = 0; k < kAppearanceModes; ++k)
    for (int c = 0; c < channels; ++c) {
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
        modes(static_cast<Eigen::Index>(c) * N + i, k) = s;
      }
    }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(modes);
  return qr.householderQ() * Eigen::MatrixXd::Identity(modes.rows(), kAppearanceModes);
}

// The appearance over the model's base mesh (2.5D or 2D): A0 from the procedural face texture
// at the UVs of the landmark vertices, interpolated over each triangle, then the modes.
void addBenchAppearance(Model& model, const TexturedMesh& mesh, unsigned seed) {
  const std::vector<int> lm = ibug68LandmarkVertices();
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

  a.modes = smoothRandomModes(frame, 1, seed);
  a.gain_offset = orthonormalGainOffset(a.modes, a.mean);
  // Unit-norm modes: lambda_k = sigma_k moves a pixel by sigma_k / sqrt(N) grey levels RMS.
  a.variances.resize(kAppearanceModes);
  for (int k = 0; k < kAppearanceModes; ++k) {
    const double rms_grey = 15.0 / (1.0 + 0.1 * k);
    a.variances[k] = rms_grey * rms_grey * N;
  }
  a.variance_kept = 0.95;
  a.training_textures = 200;
}

// The standard 2D AAM of the same face: a 2D shape model of 60 projections of random 3D
// instances (the 2D modes absorb the head turns, as a 2D AAM's do), its own base mesh of the
// same pixel count and the same kind of appearance.
Model makeBench2dModel(const Model& model3d, const TexturedMesh& mesh, int target_pixels,
                       unsigned seed) {
  std::mt19937 rng(seed * 31u + 7u);
  std::normal_distribution<double> g(0, 1);
  std::vector<std::vector<Eigen::Vector2d>> shapes;
  for (int i = 0; i < 60; ++i) {
    Eigen::VectorXd p(model3d.pdm.modeCount());
    for (int j = 0; j < p.size(); ++j) p[j] = std::sqrt(model3d.pdm.variances[j]) * g(rng);
    const Eigen::Matrix3d turn =
        rotationFromVector(Eigen::Vector3d(0.15 * g(rng), 0.25 * g(rng), 0.1 * g(rng)));
    shapes.push_back(projectedMesh(model3d, p, model3d.base_pose * RigidTransform{turn, {}}));
  }
  ShapePcaOptions pca;
  pca.variance_fraction = 0.95;
  Model m;
  m.format_version = "1.3";
  m.tool_version = kToolVersion;
  m.landmark_scheme = model3d.landmark_scheme;
  m.landmark_count = model3d.landmark_count;
  m.training_shapes = 60;
  const ShapeModel2dResult shape = buildShapeModel2d(shapes, pca);
  m.pdm2d = shape.pdm;
  m.shape_variance_kept = shape.variance_kept;
  m.camera = model3d.camera;
  std::vector<Eigen::Vector2d> s0;
  const int v = m.landmark_count;
  for (int k = 0; k < v; ++k) s0.emplace_back(m.pdm2d.s0[k], m.pdm2d.s0[v + k]);
  m.triangles = delaunayTriangles(s0);
  m.base_mesh = layoutBaseMesh(s0, m.triangles, 0, target_pixels);
  addBenchAppearance(m, mesh, seed);
  // The 2D+3D AAM's 3D shapes: the 3D model's PDM (whose projections the 2D modes span).
  m.shape3d = model3d.pdm;
  m.shape3d_source = "metric";
  validateModel(m, "2D benchmark model");
  return m;
}

// A render of a known instance and a start perturbed from it (eqs. 48-49 with k = 0.3, plus a
// millimetre or two and about a degree of pose).
struct BenchImage {
  cv::Mat image;
  InitialEstimate start;
  std::vector<Eigen::Vector2d> truth_landmarks;
  double start_rms = 0;
};

// The bench render's instance: p and lambda at half their standard deviations, the head turned.
ModelInstance benchTruth(const Model& model, std::mt19937& rng) {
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
  return truth;
}

cv::Mat renderBench(const Model& model, const ModelInstance& truth, unsigned seed) {
  MeshRenderParams params;
  params.blur_sigma = 0.5;
  params.noise_sigma = 1.0;
  params.noise_seed = seed;
  return renderModelInstance(
      model, truth,
      makeProceduralBackground(cv::Size(model.camera.width, model.camera.height), seed), params);
}

BenchImage makeBenchImage(const Model& model, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  const int n = model.pdm.modeCount(), m = model.appearance.modeCount();
  const ModelInstance truth = benchTruth(model, rng);
  BenchImage b;
  b.image = renderBench(model, truth, seed);
  b.truth_landmarks = instanceLandmarks(model, truth);
  b.start.p = truth.p;
  b.start.lambda = truth.lambda;
  perturbParameters(
      0.3, standardDeviations(model.pdm.variances).head(n),
      standardDeviations(model.appearance.variances).head(m), [&] { return g(rng); }, &b.start.p,
      &b.start.lambda);
  b.start.pose =
      truth.pose * RigidTransform{rotationFromVector(Eigen::Vector3d(0.01, -0.015, 0.005)),
                                  Eigen::Vector3d(1.0, -1.0, 2.0)};
  b.start_rms = pointRms(describeFit(model, b.start.p, b.start.pose).landmarks, b.truth_landmarks);
  return b;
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
  int n2d = 0, pixels2d = 0;             // the 2D baseline model: shape modes, base mesh pixels
  std::vector<std::vector<Cell>> cells;  // [threads index][algorithm]
  std::vector<double> floor_ms;          // [threads index]: memory_floor.h, the same run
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
                int reps, int iterations) {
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
  base.stall_iterations = 0;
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
    other.vertexCoupling();
    run.coupling_ms = msSince(t0);
  }
  const std::shared_ptr<const FitModel> fm = FitterInternals::fitModel(esfa);
  // The 2D baselines fit the same render from the true landmarks' similarity, p perturbed alike.
  const Model model2d = makeBench2dModel(model, mesh, target, 5);
  const auto fm2d = std::make_shared<const FitModel>(model2d);
  fm2d->projectOut2d();
  InitialEstimate start2d;
  {
    const Shape2dParameters truth = shapeParameters2d(model2d.pdm2d, bi.truth_landmarks);
    std::mt19937 rng(23);
    std::normal_distribution<double> g(0, 1);
    start2d.similarity = truth.q;
    start2d.p = truth.p;
    Eigen::VectorXd unused;
    perturbParameters(
        0.3, standardDeviations(model2d.pdm2d.variances).head(start2d.p.size()), Eigen::VectorXd(),
        [&] { return g(rng); }, &start2d.p, &unused);
  }
  run.n2d = model2d.pdm2d.modeCount();
  run.pixels2d = static_cast<int>(model2d.base_mesh.pixels.size());

  run.cells.assign(thread_counts.size(), std::vector<Cell>(kAlgorithmCount));
  for (size_t ti = 0; ti < thread_counts.size(); ++ti) {
    std::vector<Fitter> fitters;
    for (Algorithm a : kAlgorithms) {
      Params params = base;
      params.algorithm = a;
      params.threads = thread_counts[ti];
      fitters.push_back(FitterInternals::sharing(is2dAlgorithm(a) ? fm2d : fm, params));
    }
    auto startOf = [&](int ai) { return is2dAlgorithm(kAlgorithms[ai]) ? start2d : bi.start; };
    for (int ai = 0; ai < kAlgorithmCount; ++ai) fitters[ai].fit(bi.image, startOf(ai));  // warm-up
    // Round robin, so that the machine's drift hits every algorithm alike.
    for (int r = 0; r < reps; ++r)
      for (int ai = 0; ai < kAlgorithmCount; ++ai) {
        t0 = Clock::now();
        const FitResult res = fitters[ai].fit(bi.image, startOf(ai));
        const double ms = msSince(t0);
        Cell& c = run.cells[ti][ai];
        c.iterations = res.iterations;
        c.ms_per_it.push_back(ms / std::max(1, res.iterations));
        c.rms = pointRms(res.landmarks, bi.truth_landmarks);
        c.status = fitStatusName(res.status);
      }
    // The floor of these sizes on these threads, between the algorithms' runs and the next.
    run.floor_ms.push_back(memoryFloorMs(*fm, bi.image, bi.truth_landmarks,
                                         Eigen::VectorXf::Constant(fm->basis().cols(), 0.01f),
                                         thread_counts[ti], std::max(5, reps * iterations)));
    std::printf("  threads %-7s:", threadLabel(thread_counts[ti]).c_str());
    for (int ai = 0; ai < kAlgorithmCount; ++ai)
      std::printf(" %s %.2f", algorithmName(kAlgorithms[ai]).c_str(),
                  median(run.cells[ti][ai].ms_per_it));
    std::printf("; floor %.2f  (ms/it)\n", run.floor_ms[ti]);
    std::fflush(stdout);
  }
  return run;
}

// A fit of exactly `iterations` iterations of one level (epsilon 0, no stall stop): what the
// sections below time per iteration.
Params fixedIterations(Algorithm a, int iterations, int threads) {
  Params params;
  params.algorithm = a;
  params.max_iterations = iterations;
  params.epsilon = 0;
  params.stall_iterations = 0;
  params.threads = threads;
  params.coarse_to_fine = false;
  return params;
}

// The bench model with the appearance of `type`: A0 the feature image of the bench render warped
// at the true landmarks (so that the fit converges as the grey one does), C x N smooth random
// orthonormal modes, the orthonormalised gain and offset.
Model featureBenchModel(const Model& grey, const BenchImage& bi, FeatureType type) {
  Model m = grey;
  m.features = type;
  const TextureFrame frame = textureFrameOf(m);
  const int N = frame.pixelCount();
  AppearanceModel& a = m.appearance;
  a.mean = warpToFrame(featureImage(toGreyFloat(bi.image), type), frame, bi.truth_landmarks)
               .cast<double>();
  a.modes = smoothRandomModes(frame, featureChannels(type), 31);
  a.gain_offset = orthonormalGainOffset(a.modes, a.mean);
  for (int k = 0; k < kAppearanceModes; ++k) a.variances[k] = 0.01 * N / (1.0 + 0.1 * k);
  a.robust_scale.resize(0);
  validateModel(m, "benchmark model (" + featureName(type) + ")");
  return m;
}

// ms per iteration of ESFA, ENFA and SFA on each feature type beside grey, and the feature
// image's time per frame.
void runFeatureSection(const TexturedMesh& mesh, const std::vector<int>& sizes,
                       const std::vector<int>& thread_counts,
                       const std::vector<FeatureType>& features, int reps, int iterations) {
  if (features.empty()) return;
  const Algorithm algorithms[] = {Algorithm::kEsfa, Algorithm::kEnfa, Algorithm::kSfa};
  std::printf("\n== feature types: ms per iteration (median), ratio to grey ESFA ==\n");
  std::vector<FeatureType> types = {FeatureType::kGrey};
  types.insert(types.end(), features.begin(), features.end());
  cv::Mat frame;  // a 640x480 render, for the feature image's own time below
  for (int target : sizes) {
    const Model grey = makeBenchModel(mesh, target, 5);
    const BenchImage bi = makeBenchImage(grey, 17);
    frame = toGreyFloat(bi.image);
    for (int threads : thread_counts) {
      double grey_esfa = 0;
      for (FeatureType type : types) {
        const Model model = type == FeatureType::kGrey ? grey : featureBenchModel(grey, bi, type);
        const auto fm = std::make_shared<const FitModel>(model);
        std::printf("%6zu px x %d ch %-6s t=%-7s:", model.base_mesh.pixels.size(),
                    featureChannels(type), featureName(type).c_str(), threadLabel(threads).c_str());
        for (Algorithm a : algorithms) {
          const Fitter fitter =
              FitterInternals::sharing(fm, fixedIterations(a, iterations, threads));
          InitialEstimate start = bi.start;
          if (type != FeatureType::kGrey) start.lambda.resize(0);
          fitter.precompute();
          fitter.fit(bi.image, start);  // warm-up
          std::vector<double> ms;
          FitResult r;
          for (int k = 0; k < reps; ++k) {
            const Clock::time_point t0 = Clock::now();
            r = fitter.fit(bi.image, start);
            ms.push_back(msSince(t0) / std::max(1, r.iterations));
          }
          const double med = median(ms);
          if (type == FeatureType::kGrey && a == Algorithm::kEsfa) grey_esfa = med;
          std::printf(" %s %6.2f ms x%-5.2f (%.2f px)", algorithmName(a).c_str(), med,
                      med / grey_esfa, pointRms(r.landmarks, bi.truth_landmarks));
        }
        std::printf("\n");
        std::fflush(stdout);
      }
    }
  }
  // The feature image of one 640x480 frame, computed once per frame (and per coarse level).
  std::printf("\n== feature image per %dx%d frame (median of %d) ==\n", frame.cols, frame.rows,
              std::max(reps, 5));
  const int cv_threads = cv::getNumThreads();
  for (FeatureType type : features)
    for (int t : {1, 2}) {
      cv::setNumThreads(t);
      std::vector<double> ms;
      for (int k = 0; k < std::max(reps, 5); ++k) {
        const Clock::time_point t0 = Clock::now();
        const cv::Mat f = featureImage(frame, type);
        ms.push_back(msSince(t0));
      }
      std::printf("  %-6s OpenCV threads %d: %.2f ms\n", featureName(type).c_str(), t, median(ms));
    }
  cv::setNumThreads(cv_threads);
}

// The multi-view fit (fitter/multiview_fitter.h) of 1, 2 and 3 views against the one-view ESFA
// fit of the same model in the same run: ms per frame (the views' feature images and a fixed
// number of iterations) and per iteration. The rig: the model's camera turned about the face's
// centre by 0, -20 and +20 degrees of yaw; each view renders the same instance.
void runMultiViewSection(const TexturedMesh& mesh, const std::vector<int>& sizes,
                         const std::vector<int>& thread_counts, int reps, int iterations) {
  if (sizes.empty()) return;
  std::printf(
      "\n== multi-view ESFA: ms per frame and per iteration (median), ratio to the one-view "
      "fit ==\n");
  for (int target : sizes) {
    const Model model = makeBenchModel(mesh, target, 5);
    std::vector<RigView> rig = {RigView{model.camera, RigidTransform()}};
    const Eigen::Vector3d centre = model.base_pose.t;
    for (double yaw : {-20.0, 20.0}) {
      const Eigen::Matrix3d R = rotationFromVector(Eigen::Vector3d(0, yaw * M_PI / 180, 0));
      rig.push_back(RigView{model.camera, RigidTransform{R, centre - R * centre}});
    }
    std::mt19937 rng(29);
    const ModelInstance truth = benchTruth(model, rng);
    std::vector<cv::Mat> images;
    for (size_t k = 0; k < rig.size(); ++k) {
      ModelInstance seen = truth;
      seen.pose = rig[k].camera1_to_view * truth.pose;
      images.push_back(
          renderBench(withView(model, rig[k].camera, rig[k].camera1_to_view), seen, 40 + k));
    }
    const BenchImage bi = makeBenchImage(model, 17);  // its start, perturbed from its truth
    InitialEstimate start = bi.start;
    start.pose = truth.pose * (model.base_pose.inverse() * bi.start.pose);
    start.lambda.resize(0);
    for (int threads : thread_counts) {
      const Params params = fixedIterations(Algorithm::kEsfa, iterations, threads);
      auto time = [&](const std::function<int()>& fit) {
        fit();  // warm-up: the first fit computes the coupling
        std::vector<double> ms, per_it;
        for (int r = 0; r < reps; ++r) {
          const Clock::time_point t0 = Clock::now();
          const int its = fit();
          ms.push_back(msSince(t0));
          per_it.push_back(ms.back() / std::max(1, its));
        }
        return std::make_pair(median(ms), median(per_it));
      };
      const Fitter one(model, params);
      const auto base = time([&] { return one.fit(images[0], start).iterations; });
      std::printf("%6zu px t=%-7s: one view %7.2f ms (%5.2f ms/it)", model.base_mesh.pixels.size(),
                  threadLabel(threads).c_str(), base.first, base.second);
      for (size_t views = 1; views <= rig.size(); ++views) {
        const MultiViewFitter multi(model, {rig.begin(), rig.begin() + views}, params);
        const std::vector<cv::Mat> these(images.begin(), images.begin() + views);
        const auto t = time([&] { return multi.fit(these, start).fit.iterations; });
        std::printf(" | %zu view%s %7.2f ms x%-5.2f (%5.2f ms/it)", views, views > 1 ? "s" : "",
                    t.first, t.first / base.first, t.second);
      }
      std::printf("\n");
      std::fflush(stdout);
    }
  }
}

// The sliding contour (common/contour_slide.h): ESFA and SFA per iteration with the bench model's
// contour curves against the same model without them, in the same run, round robin. The slide
// adds a closed-form angle and a 3x6 product per contour vertex to each iteration's vertex
// Jacobians; the precomputations in the texture frame do not depend on it.
void runContourSlideSection(const TexturedMesh& mesh, const std::vector<int>& sizes, int reps,
                            int iterations) {
  std::printf("\n== sliding contour: ms per iteration (median), ratio to the fixed contour ==\n");
  for (int target : sizes) {
    const Model fixed = makeBenchModel(mesh, target, 5);
    Model sliding = fixed;
    sliding.contour_curves = contourCurvesOf(fixed);
    const BenchImage bi = makeBenchImage(fixed, 17);
    std::printf("%6zu px, %zu sliding vertices:", fixed.base_mesh.pixels.size(),
                sliding.contour_curves.size());
    for (Algorithm a : {Algorithm::kEsfa, Algorithm::kSfa}) {
      const Params params = fixedIterations(a, iterations, 1);
      const Fitter with(sliding, params), without(fixed, params);
      with.fit(bi.image, bi.start);  // warm-up: the coupling
      without.fit(bi.image, bi.start);
      std::vector<double> slid_ms, fixed_ms;
      for (int r = 0; r < reps; ++r) {
        Clock::time_point t0 = Clock::now();
        const int its = with.fit(bi.image, bi.start).iterations;
        slid_ms.push_back(msSince(t0) / std::max(1, its));
        t0 = Clock::now();
        const int fixed_its = without.fit(bi.image, bi.start).iterations;
        fixed_ms.push_back(msSince(t0) / std::max(1, fixed_its));
      }
      std::printf(" %s %.3f ms/it sliding, %.3f fixed, x%.3f;", algorithmName(a).c_str(),
                  median(slid_ms), median(fixed_ms), median(slid_ms) / median(fixed_ms));
    }
    std::printf("\n");
    std::fflush(stdout);
  }
}

// The per-iteration tables' heads: a column per size and thread count.
void printColumnHeads(const std::vector<SizeRun>& runs, const std::vector<int>& thread_counts) {
  std::printf("%-7s", "alg");
  for (const SizeRun& r : runs)
    for (int t : thread_counts) {
      char h[64];
      std::snprintf(h, sizeof(h), "%dpx t=%s", r.pixels, threadLabel(t).c_str());
      std::printf(" | %-21s", h);
    }
}

int runAll(const std::vector<int>& sizes, const std::vector<int>& thread_counts, int reps,
           int iterations, double bound_ms, const std::string& csv_path,
           const std::vector<FeatureType>& features, const std::vector<int>& multiview_sizes) {
  std::printf(
      "fitting benchmark: n = %d shape modes, m = %d eigenfaces (+ gain, offset), 68 vertices, "
      "640x480 camera; %d reps x %d iterations per cell, epsilon 0; %u hardware threads\n",
      kShapeModes, kAppearanceModes, reps, iterations, std::thread::hardware_concurrency());
  const TexturedMesh mesh = loadCanonicalFaceMesh(AAM25D_DATA_DIR "/canonical_face_model.obj");
  std::vector<SizeRun> runs;
  for (int target : sizes) runs.push_back(runSize(mesh, target, thread_counts, reps, iterations));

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
  printColumnHeads(runs, thread_counts);
  std::printf(" | %-16s | %s\n", "paper MATLAB 69K", "rms px (1st col)");
  for (int ai = 0; ai < kAlgorithmCount; ++ai) {
    std::printf("%-7s", algorithmName(kAlgorithms[ai]).c_str());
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
      "(start RMS %.2f px; the rms column shows the fits do converge, not a speed figure; the 2D "
      "baselines use a 2D model of n = %d modes and %d pixels)\n",
      runs[0].start_rms, runs[0].n2d, runs[0].pixels2d);

  // The floor: one fused pass of what every iteration must touch (memory_floor.h).
  std::printf("\n== ms per iteration against the memory floor of the same sizes, same run ==\n");
  printColumnHeads(runs, thread_counts);
  std::printf("\n%-7s", "floor");
  for (const SizeRun& r : runs)
    for (size_t ti = 0; ti < thread_counts.size(); ++ti)
      std::printf(" | %8.2f ms  x%-6.3f", r.floor_ms[ti], 1.0);
  std::printf("\n");
  for (int ai = 0; ai < kAlgorithmCount; ++ai) {
    std::printf("%-7s", algorithmName(kAlgorithms[ai]).c_str());
    for (const SizeRun& r : runs)
      for (size_t ti = 0; ti < thread_counts.size(); ++ti) {
        const double ms = median(r.cells[ti][ai].ms_per_it);
        std::printf(" | %8.2f ms  x%-6.3f", ms, ms / r.floor_ms[ti]);
      }
    std::printf("\n");
  }
  if (!csv_path.empty()) {
    // One row per (pixels, threads, algorithm): what scripts/eval/exp5_cost.sh tabulates.
    std::FILE* f = std::fopen(csv_path.c_str(), "w");
    if (!f) throw Error(csv_path, "cannot write the CSV");
    std::fprintf(f, "pixels,threads,algorithm,ms_per_iteration,ratio_to_sfa,paper_ms,rms_px\n");
    for (const SizeRun& r : runs)
      for (size_t ti = 0; ti < thread_counts.size(); ++ti)
        for (int ai = 0; ai < kAlgorithmCount; ++ai) {
          const double ms = median(r.cells[ti][ai].ms_per_it);
          std::fprintf(f, "%d,%d,%s,%.4f,%.4f,%.0f,%.3f\n", r.pixels, thread_counts[ti],
                       algorithmName(kAlgorithms[ai]).c_str(), ms,
                       ms / median(r.cells[ti][0].ms_per_it), paperMs(kAlgorithms[ai]),
                       r.cells[ti][ai].rms);
        }
    std::fclose(f);
  }

  runFeatureSection(mesh, sizes, thread_counts, features, reps, iterations);
  runMultiViewSection(mesh, multiview_sizes, thread_counts, reps, iterations);
  runContourSlideSection(mesh, sizes, reps, iterations);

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
    std::printf("ESFA / floor at %d px, 1 thread: %.3f (%.2f / %.2f ms; issue 41's target 1.3)\n",
                big.pixels, esfa / big.floor_ms[ti], esfa, big.floor_ms[ti]);
    for (size_t tj = 0; tj < thread_counts.size(); ++tj)
      if (thread_counts[tj] != 1)
        std::printf(
            "ESFA on %s threads / 1 thread at %d px: %.3f (floor %.3f; issue 41's target 0.6)\n",
            threadLabel(thread_counts[tj]).c_str(), big.pixels,
            median(big.cells[tj][2].ms_per_it) / esfa, big.floor_ms[tj] / big.floor_ms[ti]);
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
  double bound_ms = 5.0;
  std::string csv_path;
  std::vector<FeatureType> features = {FeatureType::kIgo, FeatureType::kDsift};
  std::vector<int> multiview_sizes = {25000};  // the builder's default finest level
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto value = [&]() -> std::string {
      if (a + 1 >= argc) throw Error(arg + " needs a value");
      return argv[++a];
    };
    if (arg == "--quick") {
      sizes = {20000};
      reps = 3;
      features = {FeatureType::kIgo};
      multiview_sizes = {20000};
    } else if (arg == "--multiview") {
      const std::string v = value();
      multiview_sizes = v == "none" ? std::vector<int>() : parseInts(v);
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
    } else if (arg == "--csv") {
      csv_path = value();
    } else if (arg == "--features") {
      features.clear();
      std::stringstream in(value());
      for (std::string name; std::getline(in, name, ',');) {
        if (name == "none") continue;
        const std::optional<FeatureType> t = featureTypeNamed(name);
        if (!t || *t == FeatureType::kGrey)
          throw Error("--features: expected igo, dsift or none, got '" + name + "'");
        features.push_back(*t);
      }
    } else {
      throw Error("unknown argument '" + arg +
                  "' (use --quick, --sizes P1,P2, --threads 1,0, --reps R, --iterations I, "
                  "--bound-ms B, --csv FILE, --features igo,dsift|none, --multiview P|none)");
    }
  }
  if (sizes.empty() || thread_counts.empty() || reps < 1 || iterations < 1)
    throw Error("bad --sizes, --threads, --reps or --iterations");
  for (int s : sizes)
    if (s < 1000) throw Error("--sizes: each base mesh needs at least 1000 pixels");
  return runAll(sizes, thread_counts, reps, iterations, bound_ms, csv_path, features,
                multiview_sizes);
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
