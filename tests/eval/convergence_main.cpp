// aam25d-eval-convergence: experiment 1 of the paper (section 6.1, figure 9), the frequency and
// rate of convergence of the 2.5D algorithms (NFA, SFA, ENFA, ESFA) against the 2D AAM
// baselines (PO 2D, SIC 2D) from starts perturbed off a ground truth (eqs. 48-49).
//
// Ground truth per image and model, "generated using the same AAM" as the paper's: the
// parameters of the annotation (2.5D: the PDM fitted to the landmarks, p and pose; 2D: the
// projections q, p of shapeParameters2d), lambda from Fitter::describe, refined by a fit from
// there with the model's reference algorithm (2.5D: ESFA, 2D: SIC), lambda described again at
// the refined state. An image is used only when every model's refined landmarks stay within
// --gt-max-rms of the annotation (so all algorithms see the same images).
//
// Perturbation, for each image, k and trial: p = p_GT + k sigma_p z_p, lambda = lambda_GT +
// k sigma_lambda z_lambda with z ~ N(0, I) and sigma the square roots of the model's PCA
// variances (the gain/offset entries of lambda are not perturbed); pose / similarity at the
// ground truth. The draws depend on (seed, image name, k, trial, model kind) only, so every
// algorithm of one model kind starts from the same states.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "builder/pdm_landmark_fit.h"
#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/error.h"
#include "common/model_file.h"
#include "common/progress.h"
#include "datasets/image_folder.h"
#include "datasets/landmark_io.h"
#include "fitter/algorithms.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"
#include "datasets/experiment_measures.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/fitter_internals.h"
#include "fitter/internal/shape2d.h"

namespace {

using namespace aam25d;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const char* const kUsage = R"(usage:
  aam25d-eval-convergence --model M [--model M2] [options] INPUT... -o CSV
inputs: images or folders of images, each with its ground-truth landmark file beside it (same
  stem, .dat .pts .json or .asf)
options:
  --model FILE          a 2.5D model and/or a 2D model (aam25d-build --2d) of the same training
                        set; each algorithm runs on the model of its kind
  --algorithms LIST     default po2d,sic2d,nfa,sfa,enfa,esfa (algorithms whose model kind is not
                        given are dropped from the default list with a note)
  --k LIST              perturbation factors (default 0,0.25,...,4)
  --trials N            trials per image and k (default 20)
  --max-iterations N    iteration limit per fit (default 30: the converged fits of every
                        algorithm reach 1 px well within it on IMM; see docs/results/exp1-*)
  --seed N              perturbation seed (default 1)
  --threads N           fits run in parallel over trials (default 1; 0 = all cores)
  --converge-px PX      convergence threshold on the final 2D point RMS (default 1.0, the paper's)
  --gt-iterations N     iterations of the ground-truth refinement (default 100)
  --gt-max-rms PX       keep an image only when its refined ground truth stays within this RMS of
                        the annotation for every model (default 3)
  --max-images N        use only the first N kept images (default all)
  -o CSV                per fit: algorithm, image, k, trial, start_rms_px, final_rms_px,
                        converged, status, iterations, ms, iterations_to_converge (first iterate
                        within the threshold; -1 when not converged or not recorded)
  --iterations-csv CSV  per algorithm, k and iteration (0 = start): the mean 2D RMS over the
                        converged trials (a stopped fit keeps its last iterate), count
  --gt-csv CSV          per image and model kind: kept, annotation RMS of the ground truth
)";

struct Options {
  std::vector<std::string> model_paths, inputs;
  std::vector<std::string> algorithms;
  bool algorithms_given = false;
  std::vector<double> k;
  int trials = 20, max_iterations = 30, threads = 1, gt_iterations = 100, max_images = -1;
  uint64_t seed = 1;
  double converge_px = 1.0, gt_max_rms = 3.0;
  std::string out_csv, iterations_csv, gt_csv;
};

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

double parseNumber(const std::string& flag, const std::string& text) {
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw UsageError(flag + " expects numbers, got '" + text + "'");
}

std::optional<Options> parseOptions(int argc, char** argv) {
  ArgList args(argc, argv);
  Options o;
  o.algorithms = {"po2d", "sic2d", "nfa", "sfa", "enfa", "esfa"};
  for (int i = 0; i <= 16; ++i) o.k.push_back(0.25 * i);
  while (!args.empty()) {
    const std::string a = args.next();
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return std::nullopt;
    } else if (a == "--model") {
      o.model_paths.push_back(args.value(a));
    } else if (a == "--algorithms") {
      o.algorithms = splitList(args.value(a));
      o.algorithms_given = true;
      if (o.algorithms.empty()) throw UsageError("--algorithms needs at least one name");
    } else if (a == "--k") {
      o.k.clear();
      for (const std::string& s : splitList(args.value(a))) o.k.push_back(parseNumber(a, s));
      if (o.k.empty()) throw UsageError("--k needs at least one factor");
      for (double k : o.k)
        if (k < 0) throw UsageError("--k factors must be >= 0");
    } else if (a == "--trials") {
      o.trials = args.integer(a);
      if (o.trials < 1) throw UsageError("--trials must be >= 1");
    } else if (a == "--max-iterations") {
      o.max_iterations = args.integer(a);
      if (o.max_iterations < 1 || o.max_iterations > 10000)
        throw UsageError("--max-iterations must be in 1..10000");
    } else if (a == "--seed") {
      o.seed = static_cast<uint64_t>(args.integer(a));
    } else if (a == "--threads") {
      o.threads = args.integer(a);
      if (o.threads < 0) throw UsageError("--threads must be >= 0 (0 = all cores)");
    } else if (a == "--converge-px") {
      o.converge_px = args.number(a);
      if (!(o.converge_px > 0)) throw UsageError("--converge-px must be > 0");
    } else if (a == "--gt-iterations") {
      o.gt_iterations = args.integer(a);
      if (o.gt_iterations < 1 || o.gt_iterations > 10000)
        throw UsageError("--gt-iterations must be in 1..10000");
    } else if (a == "--gt-max-rms") {
      o.gt_max_rms = args.number(a);
      if (!(o.gt_max_rms > 0)) throw UsageError("--gt-max-rms must be > 0");
    } else if (a == "--max-images") {
      o.max_images = args.integer(a);
      if (o.max_images < 1) throw UsageError("--max-images must be >= 1");
    } else if (a == "-o" || a == "--output") {
      o.out_csv = args.value(a);
    } else if (a == "--iterations-csv") {
      o.iterations_csv = args.value(a);
    } else if (a == "--gt-csv") {
      o.gt_csv = args.value(a);
    } else if (a.rfind("--", 0) == 0 || (a.size() > 1 && a[0] == '-')) {
      throw UsageError("unknown option '" + a + "'");
    } else {
      o.inputs.push_back(a);
    }
  }
  if (o.model_paths.empty()) throw UsageError("give a model file with --model");
  if (o.inputs.empty()) throw UsageError("give at least one image or folder");
  if (o.out_csv.empty()) throw UsageError("give the output CSV with -o");
  return o;
}

// ---------------------------------------------------------------------------------------------

bool is2d(Algorithm a) { return is2dAlgorithm(a); }

// FNV-1a: a stable hash of the image name, so that a subset of the images gets the same draws.
uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

// One model kind (2.5D or 2D): the shared fitting data, the ground truth per image.
struct Truth {
  bool kept = false;
  double annotation_rms = 0;  // refined ground truth vs the annotation, px
  std::string note;           // why it was not kept
  InitialEstimate state;      // p, lambda and pose / similarity of the ground truth
  std::vector<Eigen::Vector2d> landmarks;
};

struct ModelKind {
  std::string path;
  bool two_d = false;
  // The 2D+3D AAM on a 2D model with 3D shapes: its own ground truth (the constraint moves the
  // 2D optimum), refined by SIC 2D+3D.
  bool constrained = false;
  std::shared_ptr<const FitModel> fit_model;
  Eigen::VectorXd sigma_p, sigma_lambda;  // per shape mode; per appearance mode (m + 2, last 0)
  std::vector<Truth> truth;               // per image
  const Model& model() const { return fit_model->model(); }
  const char* label() const { return constrained ? "2D+3D" : two_d ? "2D" : "2.5D"; }
  const char* csvName() const { return constrained ? "2d3d" : two_d ? "2d" : "2.5d"; }
};

// The landmarks of a state without fitting.
std::vector<Eigen::Vector2d> stateLandmarks(const ModelKind& mk, const InitialEstimate& s) {
  if (mk.two_d) return shapeInstance2d(mk.model().pdm2d, s.p, s.similarity);
  return describeFit(mk.model(), s.p, s.pose).landmarks;
}

struct Image {
  std::string path, name;
  cv::Mat pixels;
  Landmarks2D annotation;
};

std::vector<Image> collectImages(const std::vector<std::string>& inputs) {
  std::vector<std::string> paths;
  for (const std::string& in : inputs) {
    if (fs::is_directory(in)) {
      for (const std::string& p : listImages(in)) paths.push_back(p);
    } else if (fs::is_regular_file(in)) {
      paths.push_back(in);
    } else {
      throw Error(in, "no such image or folder");
    }
  }
  std::vector<Image> images;
  for (const std::string& p : paths) {
    Image im;
    im.path = p;
    im.name = fs::path(p).filename().string();
    const std::optional<std::string> lm = findLandmarkFile(p);
    if (!lm) throw Error(p, "no ground-truth landmark file beside it (.pts .json .dat .asf)");
    im.annotation = readLandmarks(*lm);
    images.push_back(std::move(im));
  }
  return images;
}

// The objective of the trials and of their ground truth alike: the paper's experiment, the
// maximum-likelihood fit of one level (not the tools' defaults, MAP priors coarse to fine, whose
// minimum sits about 1.5 px from it: no trial would count as converged to it).
Params paperObjective(Algorithm algorithm, int max_iterations) {
  Params params;
  params.algorithm = algorithm;
  params.max_iterations = max_iterations;
  params.prior_weight = 0;
  params.coarse_to_fine = false;
  params.stall_iterations = 0;  // the paper stops on the update's size alone
  return params;
}

// Ground truth of one image for one model kind (see the file comment).
Truth groundTruthOrThrow(const ModelKind& mk, const Image& im, const Options& o) {
  Truth t;
  const Model& model = mk.model();
  if (static_cast<int>(im.annotation.size()) != model.vertexCount()) {
    t.note = "the annotation has " + std::to_string(im.annotation.size()) + " points, the model " +
             std::to_string(model.vertexCount());
    return t;
  }
  InitialEstimate start;
  if (mk.two_d) {
    const Shape2dParameters sp = shapeParameters2d(model.pdm2d, im.annotation.points);
    start = InitialEstimate::fromSimilarity(sp.q);
    start.p = sp.p;
  } else {
    const PdmFit pf = fitPdmToLandmarks(model.pdm, model.camera, im.annotation);
    start = InitialEstimate::fromPose(pf.pose);
    start.p = pf.p;
  }
  const Params reference = paperObjective(mk.constrained ? Algorithm::kSic2d3d
                                          : mk.two_d     ? Algorithm::kSic2d
                                                         : Algorithm::kEsfa,
                                          o.gt_iterations);
  const Fitter fitter = FitterInternals::sharing(mk.fit_model, reference);
  start.lambda = fitter.describe(im.pixels, start).lambda;
  const FitResult r = fitter.fit(im.pixels, start);
  t.state = start;
  t.state.p = r.p;
  if (mk.two_d)
    t.state.similarity = r.similarity;
  else
    t.state.pose = r.head_pose.pdm_to_camera;
  t.state.lambda = fitter.describe(im.pixels, t.state).lambda;
  t.landmarks = stateLandmarks(mk, t.state);
  t.annotation_rms = pointRms(t.landmarks, im.annotation.points);
  if (r.status == FitStatus::kDiverged) t.note = "the reference fit diverged: " + r.message;
  // The 2D+3D ground truth is that model's own optimum, which the constraint puts farther from
  // the annotation (3.2-4.5 px on the quick set's images, NRSfM of 30 shapes): the images are
  // selected by the 2.5D and 2D models' rule alone.
  else if (!mk.constrained && !(t.annotation_rms <= o.gt_max_rms))
    t.note = "the refined ground truth is " + std::to_string(t.annotation_rms) +
             " px RMS from the annotation";
  else
    t.kept = true;
  return t;
}

Truth groundTruth(const ModelKind& mk, const Image& im, const Options& o) {
  try {
    return groundTruthOrThrow(mk, im, o);
  } catch (const Error& e) {  // e.g. an image of another size than the model camera
    Truth t;
    t.note = e.what();
    return t;
  }
}

// A perturbed start (eqs. 48-49): std = k sigma per mode, pose / similarity untouched.
InitialEstimate perturb(const ModelKind& mk, const Truth& t, const std::string& image, double k,
                        int trial, uint64_t seed) {
  std::seed_seq sq{static_cast<uint32_t>(seed),
                   static_cast<uint32_t>(seed >> 32),
                   static_cast<uint32_t>(fnv1a(image)),
                   static_cast<uint32_t>(fnv1a(image) >> 32),
                   static_cast<uint32_t>(std::lround(k * 1000)),
                   static_cast<uint32_t>(trial),
                   static_cast<uint32_t>(mk.two_d ? 2 : 3)};
  std::mt19937_64 rng(sq);
  std::normal_distribution<double> g(0.0, 1.0);
  InitialEstimate s = t.state;
  perturbParameters(
      k, mk.sigma_p, mk.sigma_lambda, [&] { return g(rng); }, &s.p, &s.lambda);
  return s;
}

struct Job {
  int algorithm, image, k, trial;
};

struct Outcome {
  double start_rms = 0, final_rms = 0, ms = 0;
  bool converged = false;
  FitStatus status = FitStatus::kDiverged;
  int iterations = 0, iterations_to_converge = -1;
  std::vector<double> iterate_rms;  // start and each iterate; empty when not recorded
};

std::string fmt(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// Runs fn(i) for i in [0, n) on `threads` threads (an atomic work counter).
template <typename Fn>
void parallelFor(int threads, int n, Fn&& fn) {
  std::atomic<int> next{0};
  auto worker = [&] {
    for (int i = next++; i < n; i = next++) fn(i);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& th : pool) th.join();
}

int run(const Options& o) {
  const int threads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());

  // Models, one per kind.
  std::vector<ModelKind> kinds;
  int kind_of[3] = {-1, -1, -1};  // [0] 2.5D, [1] 2D, [2] 2D+3D (a 2D model with 3D shapes)
  for (const std::string& path : o.model_paths) {
    ModelKind mk;
    mk.path = path;
    Model model = loadModel(path);
    mk.two_d = model.is2d();
    if (kind_of[mk.two_d] >= 0)
      throw Error(path, std::string("a second ") + (mk.two_d ? "2D" : "2.5D") +
                            " model (give one model of each kind)");
    const Eigen::VectorXd& pv = mk.two_d ? model.pdm2d.variances : model.pdm.variances;
    mk.sigma_p = pv.cwiseMax(0.0).cwiseSqrt();
    const Eigen::VectorXd& av = model.appearance.variances;
    mk.sigma_lambda = Eigen::VectorXd::Zero(av.size() + 2);
    mk.sigma_lambda.head(av.size()) = av.cwiseMax(0.0).cwiseSqrt();
    const bool with_3d = model.has3dShapeFor2d();
    mk.fit_model = std::make_shared<const FitModel>(std::move(model));
    kind_of[mk.two_d] = static_cast<int>(kinds.size());
    std::printf("model %s: %s, %d shape modes, %d appearance modes, %d pixels\n", path.c_str(),
                mk.label(), mk.model().shapeModeCount(), mk.model().appearance.modeCount(),
                mk.fit_model->pixelCount());
    kinds.push_back(mk);
    if (with_3d) {
      mk.constrained = true;
      kind_of[2] = static_cast<int>(kinds.size());
      kinds.push_back(std::move(mk));
    }
  }

  // Algorithms, each with the model of its kind.
  std::vector<Algorithm> algorithms;
  std::vector<int> algorithm_kind;
  for (const std::string& name : o.algorithms) {
    Algorithm a;
    try {
      a = algorithmFromName(name);
    } catch (const Error& e) {
      throw UsageError(std::string("--algorithms: ") + e.what());
    }
    const int kind = kind_of[uses3dConstraint(a) ? 2 : is2d(a)];
    if (kind < 0) {
      if (o.algorithms_given)
        throw UsageError("--algorithms " + name + " needs a " +
                         (uses3dConstraint(a) ? "2D model with 3D shapes (--nrsfm)"
                          : is2d(a)           ? "2D model"
                                              : "2.5D model") +
                         " (--model)");
      std::printf("note: no %s model given, %s skipped\n",
                  uses3dConstraint(a) ? "2D+3D"
                  : is2d(a)           ? "2D"
                                      : "2.5D",
                  name.c_str());
      continue;
    }
    algorithms.push_back(a);
    algorithm_kind.push_back(kind);
  }
  if (algorithms.empty()) throw UsageError("no algorithm has a model of its kind");

  // Images and ground truths (in parallel over images).
  std::vector<Image> images = collectImages(o.inputs);
  for (Image& im : images) {
    im.pixels = cv::imread(im.path, cv::IMREAD_COLOR);
    if (im.pixels.empty()) throw Error(im.path, "cannot read the image");
  }
  {
    ProgressLine progress("ground truth");
    std::atomic<int> done{0};
    for (ModelKind& mk : kinds) mk.truth.assign(images.size(), Truth{});
    const int total = static_cast<int>(images.size() * kinds.size());
    std::mutex mu;
    parallelFor(threads, total, [&](int i) {
      ModelKind& mk = kinds[i % kinds.size()];
      const int im = i / static_cast<int>(kinds.size());
      Truth t = groundTruth(mk, images[im], o);
      std::lock_guard<std::mutex> lock(mu);
      mk.truth[im] = std::move(t);
      progress.update(++done, total);
    });
    progress.finish();
  }
  std::vector<int> used;
  for (size_t i = 0; i < images.size(); ++i) {
    bool all = true;
    for (const ModelKind& mk : kinds) all = all && mk.truth[i].kept;
    if (all && (o.max_images < 0 || static_cast<int>(used.size()) < o.max_images))
      used.push_back(static_cast<int>(i));
  }
  for (const ModelKind& mk : kinds) {
    std::vector<double> kept_rms;
    for (const Truth& t : mk.truth)
      if (t.kept) kept_rms.push_back(t.annotation_rms);
    const double mean =
        kept_rms.empty() ? 0
                         : std::accumulate(kept_rms.begin(), kept_rms.end(), 0.0) / kept_rms.size();
    const double worst = kept_rms.empty() ? 0 : *std::max_element(kept_rms.begin(), kept_rms.end());
    std::printf(
        "ground truth %s: %zu of %zu images kept (refined within %.1f px of the annotation), "
        "annotation RMS of the kept: mean %.2f px, max %.2f px\n",
        mk.label(), kept_rms.size(), images.size(), o.gt_max_rms, mean, worst);
    for (size_t i = 0; i < images.size(); ++i)
      if (!mk.truth[i].kept)
        std::printf("  %s dropped (%s): %s\n", images[i].name.c_str(), mk.label(),
                    mk.truth[i].note.c_str());
  }
  std::printf("images used (kept for every model%s): %zu\n",
              o.max_images > 0 ? ", --max-images" : "", used.size());
  if (!o.gt_csv.empty())
    writeFileAtomically(o.gt_csv, [&](std::ostream& f) {
      f << "image,model,kept,annotation_rms_px,note\n";
      for (size_t i = 0; i < images.size(); ++i)
        for (const ModelKind& mk : kinds)
          f << images[i].name << ',' << mk.csvName() << ',' << mk.truth[i].kept << ','
            << fmt(mk.truth[i].annotation_rms) << ",\"" << mk.truth[i].note << "\"\n";
    });
  if (used.empty()) throw Error("no image has a ground truth within --gt-max-rms for every model");

  // The fits.
  std::vector<Fitter> fitters;
  for (size_t a = 0; a < algorithms.size(); ++a) {
    Params params = paperObjective(algorithms[a], o.max_iterations);
    params.record_iterates = true;
    fitters.push_back(FitterInternals::sharing(kinds[algorithm_kind[a]].fit_model, params));
  }
  std::vector<Job> jobs;
  for (int a = 0; a < static_cast<int>(algorithms.size()); ++a)
    for (int im : used)
      for (int k = 0; k < static_cast<int>(o.k.size()); ++k)
        for (int t = 0; t < o.trials; ++t) jobs.push_back({a, im, k, t});
  std::vector<Outcome> outcomes(jobs.size());
  const auto t0 = Clock::now();
  {
    ProgressLine progress("fits");
    std::atomic<int> done{0};
    std::mutex mu;
    parallelFor(threads, static_cast<int>(jobs.size()), [&](int j) {
      const Job& job = jobs[j];
      const ModelKind& mk = kinds[algorithm_kind[job.algorithm]];
      const Truth& truth = mk.truth[job.image];
      const InitialEstimate start =
          perturb(mk, truth, images[job.image].name, o.k[job.k], job.trial, o.seed);
      Outcome& out = outcomes[j];
      out.start_rms = pointRms(stateLandmarks(mk, start), truth.landmarks);
      const auto f0 = Clock::now();
      const FitResult r = fitters[job.algorithm].fit(images[job.image].pixels, start);
      out.ms = std::chrono::duration<double, std::milli>(Clock::now() - f0).count();
      out.status = r.status;
      out.iterations = r.iterations;
      out.final_rms = r.landmarks.size() == truth.landmarks.size()
                          ? pointRms(r.landmarks, truth.landmarks)
                          : std::numeric_limits<double>::infinity();
      if (!std::isfinite(out.final_rms)) out.final_rms = 1e9;
      out.converged = out.final_rms <= o.converge_px;
      for (const auto& lm : r.iterate_landmarks)
        out.iterate_rms.push_back(pointRms(lm, truth.landmarks));
      if (out.converged)
        for (size_t i = 0; i < out.iterate_rms.size(); ++i)
          if (out.iterate_rms[i] <= o.converge_px) {
            out.iterations_to_converge = static_cast<int>(i);
            break;
          }
      std::lock_guard<std::mutex> lock(mu);
      progress.update(++done, static_cast<int>(jobs.size()));
    });
    progress.finish();
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - t0).count();

  writeFileAtomically(o.out_csv, [&](std::ostream& f) {
    f << "algorithm,image,k,trial,start_rms_px,final_rms_px,converged,status,iterations,ms,"
         "iterations_to_converge\n";
    for (size_t j = 0; j < jobs.size(); ++j) {
      const Job& job = jobs[j];
      const Outcome& r = outcomes[j];
      f << algorithmName(algorithms[job.algorithm]) << ',' << images[job.image].name << ','
        << fmt(o.k[job.k], 3) << ',' << job.trial << ',' << fmt(r.start_rms) << ','
        << fmt(r.final_rms) << ',' << (r.converged ? 1 : 0) << ',' << fitStatusName(r.status) << ','
        << r.iterations << ',' << fmt(r.ms, 1) << ',' << r.iterations_to_converge << '\n';
    }
  });

  // Figure 9b: mean RMS per iteration over the converged trials; a fit that stopped early keeps
  // its last iterate for the later iterations.
  if (!o.iterations_csv.empty())
    writeFileAtomically(o.iterations_csv, [&](std::ostream& f) {
      f << "algorithm,k,iteration,mean_rms_px,count\n";
      for (size_t a = 0; a < algorithms.size(); ++a)
        for (size_t k = 0; k < o.k.size(); ++k) {
          std::vector<double> sum(o.max_iterations + 1, 0.0);
          int count = 0;
          for (size_t j = 0; j < jobs.size(); ++j) {
            const Outcome& r = outcomes[j];
            if (jobs[j].algorithm != static_cast<int>(a) || jobs[j].k != static_cast<int>(k) ||
                !r.converged || r.iterate_rms.empty())
              continue;
            ++count;
            for (int i = 0; i <= o.max_iterations; ++i)
              sum[i] += r.iterate_rms[std::min<size_t>(i, r.iterate_rms.size() - 1)];
          }
          if (count == 0) continue;
          for (int i = 0; i <= o.max_iterations; ++i)
            f << algorithmName(algorithms[a]) << ',' << fmt(o.k[k], 3) << ',' << i << ','
              << fmt(sum[i] / count) << ',' << count << '\n';
        }
    });

  // A short table on stdout.
  std::printf("%zu fits in %.1f s on %d thread(s)\n", jobs.size(), wall_s, threads);
  std::printf("%-8s %8s %10s %10s %10s\n", "algo", "conv %", "median ms", "mean it", "it to 1px");
  for (size_t a = 0; a < algorithms.size(); ++a) {
    int n = 0, conv = 0;
    double it = 0, it1 = 0;
    int n1 = 0;
    std::vector<double> ms;
    for (size_t j = 0; j < jobs.size(); ++j) {
      if (jobs[j].algorithm != static_cast<int>(a)) continue;
      const Outcome& r = outcomes[j];
      ++n;
      ms.push_back(r.ms);
      if (!r.converged) continue;
      ++conv;
      it += r.iterations;
      if (r.iterations_to_converge >= 0) {
        it1 += r.iterations_to_converge;
        ++n1;
      }
    }
    std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
    std::printf("%-8s %8.1f %10.1f %10.2f %10.2f\n", algorithmName(algorithms[a]).c_str(),
                100.0 * conv / std::max(1, n), ms[ms.size() / 2], conv ? it / conv : 0.0,
                n1 ? it1 / n1 : -1.0);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  aam25d::exitOnVersionFlag("aam25d-eval-convergence", argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // report lines in order with the progress lines
  return runTool("aam25d-eval-convergence", kUsage, [&] {
    const std::optional<Options> o = parseOptions(argc, argv);
    return o ? run(*o) : 0;
  });
}
