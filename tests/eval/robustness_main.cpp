// aam25d-eval-robustness: experiment 3 of the paper (section 6.3, figure 11). A real near-frontal
// image is fitted with ESFA; the fitted instance (p, pose, lambda: a fixed appearance) is then
// rendered with the head rotated about its own centre in roll, pitch and yaw, 0 -> +max and
// 0 -> -max, and every algorithm tracks each half-sequence frame by frame from the frontal frame.
// Scores against the renders' exact landmarks; optionally with a fixed occluder over every frame.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/error.h"
#include "common/model_file.h"
#include "datasets/landmark_io.h"
#include "datasets/model_render.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"
#include "fitter/internal/pose.h"

namespace {

using namespace aam25d;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Points2 = std::vector<Eigen::Vector2d>;

const char* const kUsage = R"(usage:
  aam25d-eval-robustness --model MODEL --image IMAGE -o CSV [options]
  --model FILE         2.5D model with per-pixel robust scales (aam25d-build writes them)
  --image FILE         a near-frontal image of the model camera's size (e.g. IMM 01-1m.jpg)
  --landmarks FILE     its landmarks (default: the .pts/.json/.dat/.asf beside the image)
  --algorithms LIST    default rsfa,rnfa,ersfa,ernfa,sfa,nfa,esfa,enfa
  --axes LIST          roll (camera viewing axis), pitch (horizontal), yaw (vertical); default all
  --occlusion LIST     none (plain renders), block (striped box over the lower-right quarter of
                       the frontal face's landmark box, fixed in the image); default none,block
  --max-angle DEG      each half-sequence runs 0 -> +DEG and 0 -> -DEG (default 90)
  --step DEG           angle step (default 1)
  --max-iterations N   per tracked frame (default 40)
  --reference-iterations N  ESFA iterations of the reference fit (default 100)
  --threads N          sequences fitted in parallel (default 1)
  --frames DIR         write crops of the frames at 0, +-30, +-60, +-90 deg with the first
                       algorithm's fitted landmarks (PNG)
  -o FILE              CSV: algorithm,axis,occlusion,angle_deg,rms_px,rotation_error_deg,status,
                       iterations,ms
Robust algorithms use the model's MAD scales (RobustScale::kModelMad). Renders have a grey
background: the real image behind a turned head would show the original face beside it.
)";

struct Options {
  std::string model, image, landmarks, csv, frames;
  std::vector<Algorithm> algorithms;
  std::vector<std::string> axes, occlusions;
  int max_angle = 90, step = 1, max_iterations = 40, reference_iterations = 100, threads = 1;
};

std::vector<std::string> splitList(const std::string& flag, const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  if (out.empty()) throw UsageError(flag + " needs a comma-separated list");
  return out;
}

void checkChoices(const std::string& flag, const std::vector<std::string>& values,
                  const std::vector<std::string>& allowed) {
  for (const std::string& v : values)
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end())
      throw UsageError(flag + ": unknown value '" + v + "'");
}

std::optional<Options> parseOptions(int argc, char** argv) {
  ArgList args(argc, argv);
  Options o;
  std::string algorithms = "rsfa,rnfa,ersfa,ernfa,sfa,nfa,esfa,enfa", axes = "roll,pitch,yaw",
              occlusions = "none,block";
  auto positive = [&](const std::string& flag) {
    const int v = args.integer(flag);
    if (v < 1) throw UsageError(flag + " must be >= 1");
    return v;
  };
  while (!args.empty()) {
    const std::string a = args.next();
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return std::nullopt;
    } else if (a == "--model") {
      o.model = args.value(a);
    } else if (a == "--image") {
      o.image = args.value(a);
    } else if (a == "--landmarks") {
      o.landmarks = args.value(a);
    } else if (a == "--algorithms") {
      algorithms = args.value(a);
    } else if (a == "--axes") {
      axes = args.value(a);
    } else if (a == "--occlusion") {
      occlusions = args.value(a);
    } else if (a == "--max-angle") {
      o.max_angle = args.integer(a);
      if (o.max_angle < 0 || o.max_angle > 180) throw UsageError("--max-angle must be in 0..180");
    } else if (a == "--step") {
      o.step = positive(a);
    } else if (a == "--max-iterations") {
      o.max_iterations = positive(a);
    } else if (a == "--reference-iterations") {
      o.reference_iterations = positive(a);
    } else if (a == "--threads") {
      o.threads = positive(a);
    } else if (a == "--frames") {
      o.frames = args.value(a);
    } else if (a == "-o") {
      o.csv = args.value(a);
    } else {
      throw UsageError("unknown argument '" + a + "'");
    }
  }
  if (o.model.empty() || o.image.empty() || o.csv.empty())
    throw UsageError("give --model, --image and -o");
  for (const std::string& name : splitList("--algorithms", algorithms)) {
    try {
      o.algorithms.push_back(algorithmFromName(name));
    } catch (const Error&) {
      throw UsageError("--algorithms: unknown algorithm '" + name + "'");
    }
  }
  o.axes = splitList("--axes", axes);
  checkChoices("--axes", o.axes, {"roll", "pitch", "yaw"});
  o.occlusions = splitList("--occlusion", occlusions);
  checkChoices("--occlusion", o.occlusions, {"none", "block"});
  return o;
}

// The camera-frame axis a head turn is about: roll about the viewing axis (z), pitch about the
// horizontal (x), yaw about the vertical (y); positive angles by the right-hand rule.
Eigen::Vector3d axisVector(const std::string& axis) {
  if (axis == "roll") return Eigen::Vector3d::UnitZ();
  if (axis == "pitch") return Eigen::Vector3d::UnitX();
  return Eigen::Vector3d::UnitY();
}

// `reference` turned by `degrees` about `axis` (camera frame) through the head centre.
ModelInstance turned(const ModelInstance& reference, const Eigen::Vector3d& centre,
                     const Eigen::Vector3d& axis, double degrees) {
  const RigidTransform turn{rotationFromVector(axis * degrees * M_PI / 180.0), centre};
  const RigidTransform to_centre{Eigen::Matrix3d::Identity(), -centre};
  ModelInstance out = reference;
  out.pose = turn * to_centre * reference.pose;
  return out;
}

cv::Rect2d landmarkBox(const Points2& points) {
  Eigen::Vector2d lo = points[0], hi = points[0];
  for (const Eigen::Vector2d& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return {lo.x(), lo.y(), hi.x() - lo.x(), hi.y() - lo.y()};
}

// Black and white diagonal stripes, 6 px wide: nothing like skin, strong gradients.
void drawOccluder(cv::Mat& image, const cv::Rect& box) {
  const cv::Rect r = box & cv::Rect(0, 0, image.cols, image.rows);
  for (int y = r.y; y < r.y + r.height; ++y)
    for (int x = r.x; x < r.x + r.width; ++x) {
      const uint8_t v = ((x + y) / 6) % 2 ? 230 : 20;
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
    }
}

struct Experiment {
  const Model* model;
  ModelInstance reference;
  Eigen::Vector3d centre;
  cv::Rect occluder;
  cv::Rect2d crop;  // the frame crop written with --frames (around the frontal face)
};

struct Sequence {
  Algorithm algorithm;
  std::string axis, occlusion;
  bool write_frames = false;
};

struct Row {
  int angle;
  double rms, rotation_error, ms;
  FitStatus status;
  int iterations;
};

cv::Mat renderFrame(const Experiment& e, const ModelInstance& truth, bool occluded) {
  cv::Mat image = renderModelInstance(*e.model, truth);
  if (occluded) drawOccluder(image, e.occluder);
  return image;
}

void writeCrop(const std::string& dir, const Experiment& e, const Sequence& s, int angle,
               cv::Mat image, const Points2& fitted) {
  for (const Eigen::Vector2d& p : fitted)
    cv::circle(image, cv::Point2d(p.x(), p.y()), 2, cv::Scalar(0, 220, 0), cv::FILLED, cv::LINE_AA);
  cv::Mat crop;
  cv::getRectSubPix(image, e.crop.size(), (e.crop.tl() + e.crop.br()) * 0.5, crop);
  const std::string path =
      (fs::path(dir) / (s.axis + "_" + s.occlusion + "_" + std::to_string(angle) + ".png"))
          .string();
  writePathAtomically(path, [&](const std::string& tmp) {
    if (!cv::imwrite(tmp, crop)) throw Error(path, "cannot write the PNG");
  });
}

// One sequence: the frontal frame fitted from the reference parameters, then each half
// (0 -> +max, 0 -> -max) tracked from that fit, frame n starting from frame n-1's result.
std::vector<Row> runSequence(const Experiment& e, const Fitter& fitter, const Sequence& s,
                             int max_angle, int step, const std::string& frames_dir) {
  const Eigen::Vector3d axis = axisVector(s.axis);
  std::vector<Row> rows;
  // Fits the frame at `angle` from `start`; returns where the next frame starts.
  auto fitFrame = [&](int angle, const InitialEstimate& start) {
    const ModelInstance truth = turned(e.reference, e.centre, axis, angle);
    const cv::Mat image = renderFrame(e, truth, s.occlusion == "block");
    const Clock::time_point t0 = Clock::now();
    const FitResult r = fitter.fit(image, start);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    const bool usable = r.landmarks.size() == size_t(e.model->pdm.vertexCount());
    Row row{angle, NAN, NAN, ms, r.status, r.iterations};
    if (usable) {
      row.rms = pointRms(r.landmarks, instanceLandmarks(*e.model, truth));
      row.rotation_error =
          rotationVector(r.head_pose.pdm_to_camera.R * truth.pose.R.transpose()).norm() * 180 /
          M_PI;
    }
    rows.push_back(row);
    if (s.write_frames && !frames_dir.empty() && angle % 30 == 0)
      writeCrop(frames_dir, e, s, angle, image, usable ? r.landmarks : Points2{});
    return usable ? InitialEstimate{r.head_pose.pdm_to_camera, r.p, r.lambda} : start;
  };
  const InitialEstimate frontal =
      fitFrame(0, InitialEstimate{e.reference.pose, e.reference.p, e.reference.lambda});
  for (int sign : {+1, -1}) {
    InitialEstimate current = frontal;
    for (int a = step; a <= max_angle; a += step) current = fitFrame(sign * a, current);
  }
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.angle < b.angle; });
  return rows;
}

int run(int argc, char** argv) {
  const std::optional<Options> parsed = parseOptions(argc, argv);
  if (!parsed) return 0;
  const Options& o = *parsed;

  const Model model = loadModel(o.model);
  if (model.appearance.robust_scale.size() == 0)
    throw Error(o.model,
                "the model holds no per-pixel robust scales (appearance.robust_scale): build it "
                "with aam25d-build");
  const cv::Mat image = cv::imread(o.image, cv::IMREAD_COLOR);
  if (image.empty()) throw Error(o.image, "cannot read the image");
  if (image.cols != model.camera.width || image.rows != model.camera.height)
    throw Error(o.image, "the image is " + std::to_string(image.cols) + "x" +
                             std::to_string(image.rows) + " but the model camera is " +
                             std::to_string(model.camera.width) + "x" +
                             std::to_string(model.camera.height));
  std::string landmark_path = o.landmarks;
  if (landmark_path.empty()) {
    const std::optional<std::string> found = findLandmarkFile(o.image);
    if (!found) throw Error(o.image, "no landmark file beside the image (give --landmarks)");
    landmark_path = *found;
  }
  const int v = model.pdm.vertexCount();
  const Landmarks2D landmarks = readLandmarks(landmark_path, v);

  // The reference: ESFA from the landmarks' pose, as the paper's "current 3D mesh location".
  Params reference_params;
  reference_params.algorithm = Algorithm::kEsfa;
  reference_params.max_iterations = o.reference_iterations;
  reference_params.prior_weight = 0;        // the paper's experiment: maximum-likelihood fits
  reference_params.coarse_to_fine = false;  // of one level
  const FitResult ref = Fitter(model, reference_params)
                            .fit(image, initialEstimateFromLandmarks(model, landmarks.points));
  std::fprintf(stderr,
               "reference ESFA fit of %s: %s after %d iterations, %.2f px from the annotation, "
               "yaw %.1f pitch %.1f roll %.1f deg\n",
               o.image.c_str(), fitStatusName(ref.status).c_str(), ref.iterations,
               pointRms(ref.landmarks, landmarks.points), ref.head_pose.yaw, ref.head_pose.pitch,
               ref.head_pose.roll);
  Experiment e;
  e.model = &model;
  e.reference = ModelInstance{ref.p, ref.head_pose.pdm_to_camera, ref.lambda};
  e.centre = instanceCameraPoints(model, e.reference).rowwise().mean();
  const cv::Rect2d box = landmarkBox(instanceLandmarks(model, e.reference));
  e.occluder = cv::Rect(cv::Point(int(box.x + box.width / 2), int(box.y + box.height / 2)),
                        cv::Point(int(box.br().x), int(box.br().y)));
  const double side = 1.6 * std::max(box.width, box.height);
  e.crop = cv::Rect2d(box.x + (box.width - side) / 2, box.y + (box.height - side) / 2, side, side);
  if (!o.frames.empty()) fs::create_directories(o.frames);

  std::vector<Fitter> fitters;
  for (Algorithm a : o.algorithms) {
    Params p;
    p.algorithm = a;
    p.max_iterations = o.max_iterations;
    p.prior_weight = 0;
    p.coarse_to_fine = false;
    if (isRobust(a)) p.robust_scale = RobustScale::kModelMad;
    fitters.emplace_back(model, p);
  }
  std::vector<Sequence> sequences;
  std::vector<size_t> fitter_of;
  for (size_t i = 0; i < o.algorithms.size(); ++i)
    for (const std::string& occlusion : o.occlusions)
      for (const std::string& axis : o.axes) {
        sequences.push_back({o.algorithms[i], axis, occlusion, i == 0});
        fitter_of.push_back(i);
      }

  std::vector<std::vector<Row>> results(sequences.size());
  std::atomic<size_t> next{0};
  std::mutex log_mutex;
  std::exception_ptr failure;
  auto worker = [&] {
    for (size_t i; (i = next++) < sequences.size();) {
      try {
        const Clock::time_point t0 = Clock::now();
        results[i] =
            runSequence(e, fitters[fitter_of[i]], sequences[i], o.max_angle, o.step, o.frames);
        double worst = 0;
        for (const Row& r : results[i])
          worst = std::max(worst, std::isnan(r.rms) ? INFINITY : r.rms);
        const std::lock_guard<std::mutex> lock(log_mutex);
        std::fprintf(stderr, "[%zu/%zu] %s %s %s: %zu frames, worst %.2f px, %.1f s\n", i + 1,
                     sequences.size(), algorithmName(sequences[i].algorithm).c_str(),
                     sequences[i].axis.c_str(), sequences[i].occlusion.c_str(), results[i].size(),
                     worst, std::chrono::duration<double>(Clock::now() - t0).count());
      } catch (...) {
        const std::lock_guard<std::mutex> lock(log_mutex);
        if (!failure) failure = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::min<int>(o.threads, sequences.size()); ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  writeFileAtomically(o.csv, [&](std::ostream& out) {
    out << "algorithm,axis,occlusion,angle_deg,rms_px,rotation_error_deg,status,iterations,ms\n";
    char line[256];
    for (size_t i = 0; i < sequences.size(); ++i)
      for (const Row& r : results[i]) {
        std::snprintf(line, sizeof line, "%s,%s,%s,%d,%.4f,%.4f,%s,%d,%.1f\n",
                      algorithmName(sequences[i].algorithm).c_str(), sequences[i].axis.c_str(),
                      sequences[i].occlusion.c_str(), r.angle, r.rms, r.rotation_error,
                      fitStatusName(r.status).c_str(), r.iterations, r.ms);
        out << line;
      }
  });
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  aam25d::exitOnVersionFlag("aam25d-eval-robustness", argc, argv);
  return aam25d::runTool("aam25d-eval-robustness", kUsage, [&] { return run(argc, argv); });
}
