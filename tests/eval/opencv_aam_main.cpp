// aam25d-eval-opencv-aam: OpenCV's 2D AAM (cv::face::FacemarkAAM, opencv_contrib) as an outside
// peer on IMM, on the splits of experiment 2 (paper section 6.2, figure 10).
//
//   train --out MODEL.yaml [options] IMAGE_OR_DIR...
//     FacemarkAAM trained on the annotated images (landmarks: same stem, .dat/.pts/.asf/.json).
//     The model file is OpenCV's own (FacemarkAAM::loadModel reads it); the driver appends its
//     records (aam25d_*: the parameters used, the detector-box relation measured on the training
//     images, the training time).
//   fit --model MODEL.yaml --csv OUT.csv [options] IMAGE_OR_DIR...
//     Viola-Jones start (fitter/initial_estimate.h FaceDetector, the cascade our fitter uses):
//     the model's mean shape placed in the largest detection by the box relation, passed to
//     FacemarkAAM::fitConfig as Config(R = I, t, scale). One CSV row per image:
//     algorithm,fraction,test_set,image,rms_px,status,iterations,seconds
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/face.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/error.h"
#include "common/progress.h"
#include "common/statistics.h"
#include "datasets/image_folder.h"
#include "datasets/landmark_io.h"
#include "fitter/haar_face_detector.h"
#include "fitter/initial_estimate.h"

namespace fs = std::filesystem;
using namespace aam25d;

namespace {

const char* kUsage =
    "usage:\n"
    "  aam25d-eval-opencv-aam train --out MODEL.yaml [--scales S,...] [--max-m K] [--max-n K]\n"
    "                               [--points I,J,...] IMAGE_OR_DIR...\n"
    "  aam25d-eval-opencv-aam fit --model MODEL.yaml --csv OUT.csv [--fraction F]\n"
    "                             [--test-set NAME] [--n-iter N] [--m M] [--n N] [--scale-idx I]\n"
    "                             [--points-out DIR] IMAGE_OR_DIR...\n"
    "train: FacemarkAAM on the annotated images (landmark file: same stem, .dat/.pts/.asf/.json).\n"
    "  --scales   model scales (FacemarkAAM::Params::scales; 2 = texture at half size) [1]\n"
    "  --max-m    texture PCA components kept (Params::max_m) [training images - 2, <= 550]\n"
    "  --max-n    shape PCA components kept (Params::max_n) [136]\n"
    "  --points   0-based landmark subset to model (default: all)\n"
    "fit: Viola-Jones start, FacemarkAAM::fitConfig, one CSV row per image\n"
    "  (algorithm,fraction,test_set,image,rms_px,status,iterations,seconds).\n"
    "  --n-iter   iterations (Params::n_iter; FacemarkAAM always runs all of them) [model's]\n"
    "  --m, --n   texture / shape components used in fitting (Params::m, n) [model's]\n"
    "  --scale-idx  model scale used (Config::model_scale_idx) [0]\n"
    "  --points-out DIR  also write each fitted shape as DIR/<stem>.pts\n";

struct Sample {
  std::string image;
  Landmarks2D landmarks;
};

std::vector<std::string> imagesOf(const std::vector<std::string>& inputs) {
  std::vector<std::string> images;
  for (const std::string& in : inputs) {
    if (fs::is_directory(in)) {
      for (const std::string& f : listImages(in)) images.push_back(f);
    } else if (fs::is_regular_file(in)) {
      images.push_back(in);
    } else {
      throw Error(in, "no such image or folder");
    }
  }
  if (images.empty()) throw UsageError("no images given");
  return images;
}

Sample sampleOf(const std::string& image, int expected_count) {
  const std::optional<std::string> file = findLandmarkFile(image);
  if (!file) throw Error(image, "no landmark file beside it (.pts, .json, .dat or .asf)");
  return {image, readLandmarks(*file, expected_count)};
}

std::vector<int> parseIntList(const std::string& flag, const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      out.push_back(std::stoi(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UsageError(flag + " expects comma-separated integers, got '" + text + "'");
    }
  }
  if (out.empty()) throw UsageError(flag + " is empty");
  return out;
}

std::vector<float> parseFloatList(const std::string& flag, const std::string& text) {
  std::vector<float> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      out.push_back(std::stof(item, &used));
      if (used != item.size() || !(out.back() > 0)) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UsageError(flag + " expects comma-separated positive numbers, got '" + text + "'");
    }
  }
  if (out.empty()) throw UsageError(flag + " is empty");
  return out;
}

std::vector<cv::Point2f> toCv(const Landmarks2D& l, const std::vector<int>& subset) {
  std::vector<cv::Point2f> out;
  for (int i : subset) {
    if (i < 0 || i >= static_cast<int>(l.size()))
      throw Error(l.source, "landmark index " + std::to_string(i) + " out of range (file has " +
                                std::to_string(l.size()) + ")");
    out.emplace_back(static_cast<float>(l.points[i].x()), static_cast<float>(l.points[i].y()));
  }
  return out;
}

struct Bounds {
  cv::Point2d lo, hi;
  cv::Point2d centre() const { return 0.5 * (lo + hi); }
  double width() const { return hi.x - lo.x; }
};

Bounds boundsOf(const std::vector<cv::Point2f>& pts) {
  Bounds b{cv::Point2d(pts[0]), cv::Point2d(pts[0])};
  for (const auto& p : pts) {
    b.lo.x = std::min(b.lo.x, double(p.x));
    b.lo.y = std::min(b.lo.y, double(p.y));
    b.hi.x = std::max(b.hi.x, double(p.x));
    b.hi.y = std::max(b.hi.y, double(p.y));
  }
  return b;
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// ---------------------------------------------------------------------------------------- train

int train(ArgList& args) {
  std::string out;
  std::vector<float> scales{1.0f};
  int max_m = -1, max_n = 136;
  std::vector<int> subset;
  std::vector<std::string> inputs;
  while (!args.empty()) {
    const std::string a = args.next();
    if (a == "--out")
      out = args.value(a);
    else if (a == "--scales")
      scales = parseFloatList(a, args.value(a));
    else if (a == "--max-m")
      max_m = args.integer(a);
    else if (a == "--max-n")
      max_n = args.integer(a);
    else if (a == "--points")
      subset = parseIntList(a, args.value(a));
    else if (a.rfind("--", 0) == 0)
      throw UsageError("unknown option " + a);
    else
      inputs.push_back(a);
  }
  if (out.empty()) throw UsageError("train needs --out MODEL.yaml");
  const std::vector<std::string> images = imagesOf(inputs);

  // Training samples: grey images (FacemarkAAM converts to grey anyway; a third of the memory).
  std::vector<Sample> samples;
  std::vector<cv::Mat> greys;
  int count = -1;
  for (const std::string& im : images) {
    samples.push_back(sampleOf(im, count));
    count = static_cast<int>(samples.back().landmarks.size());
    cv::Mat g = cv::imread(im, cv::IMREAD_GRAYSCALE);
    if (g.empty()) throw Error(im, "cannot read the image");
    greys.push_back(g);
  }
  if (subset.empty())
    for (int i = 0; i < count; ++i) subset.push_back(i);
  const int n_train = static_cast<int>(samples.size());
  if (n_train < 3) throw UsageError("train needs at least 3 annotated images");
  // The texture PCA of FacemarkAAM keeps min(max_m, images) eigenvectors of the Gram matrix
  // and divides by sqrt(eigenvalue): the last one (mean-subtracted data has rank images - 1)
  // is ~0, so keeping it gives a garbage basis column. Keep at most images - 2.
  if (max_m < 0) max_m = std::min(550, n_train - 2);

  // Where the landmarks sit in the face detection (as aam25d-build measures it for our models).
  const HaarFaceDetector detector;
  std::vector<BoxRelation> relations;
  for (size_t i = 0; i < samples.size(); ++i) {
    std::vector<Eigen::Vector2d> points;
    for (const cv::Point2f& p : toCv(samples[i].landmarks, subset)) points.emplace_back(p.x, p.y);
    if (const auto r = boxRelationInImage(detector, greys[i], points)) relations.push_back(*r);
  }
  const BoxRelation rel = medianBoxRelation(relations).value_or(defaultBoxRelation("haar"));

  cv::face::FacemarkAAM::Params params;
  params.scales = scales;
  params.max_m = max_m;
  params.max_n = max_n;
  params.verbose = false;
  params.save_model = true;

  double train_seconds = 0;
  writePathAtomically(out, [&](const std::string& tmp) {
    params.model_filename = tmp;
    cv::Ptr<cv::face::FacemarkAAM> aam = cv::face::FacemarkAAM::create(params);
    for (size_t i = 0; i < samples.size(); ++i) {
      std::vector<cv::Point2f> pts = toCv(samples[i].landmarks, subset);
      aam->addTrainingSample(greys[i], pts);
    }
    std::cerr << "training FacemarkAAM on " << n_train << " images, " << subset.size()
              << " points, scales";
    for (float s : scales) std::cerr << " " << s;
    std::cerr << ", max_m " << max_m << ", max_n " << max_n << " ...\n";
    const auto t0 = std::chrono::steady_clock::now();
    try {
      aam->training();
    } catch (const cv::Exception& e) {
      throw Error(out, std::string("FacemarkAAM training failed: ") + e.what());
    }
    train_seconds = secondsSince(t0);
    cv::FileStorage fsw(tmp, cv::FileStorage::APPEND);
    if (!fsw.isOpened()) throw Error(tmp, "cannot reopen the trained model to append records");
    fsw << "aam25d_tool"
        << "aam25d-eval-opencv-aam";
    fsw << "aam25d_opencv_version" << CV_VERSION;
    fsw << "aam25d_training_images" << n_train;
    fsw << "aam25d_points" << subset;
    fsw << "aam25d_box_relation" << std::vector<double>{rel.dx, rel.dy, rel.width};
    fsw << "aam25d_box_relation_detections" << static_cast<int>(relations.size());
    fsw << "aam25d_max_m" << max_m << "aam25d_max_n" << max_n;
    fsw << "aam25d_training_seconds" << train_seconds;
    fsw.release();
  });

  // What the model holds (the saved file is the only public view of FacemarkAAM::Model).
  cv::FileStorage fsr(out, cv::FileStorage::READ);
  std::vector<cv::Vec3i> tri;
  fsr["AAM_tri"] >> tri;
  cv::Mat S, Q;
  fsr["S"] >> S;
  fsr["Q"] >> Q;
  std::printf("model %s: %d images, %zu points, %zu triangles, shape S %dx%d, Q %dx%d\n",
              out.c_str(), n_train, subset.size(), tri.size(), S.rows, S.cols, Q.rows, Q.cols);
  for (size_t k = 0; k < scales.size(); ++k) {
    cv::Mat A, AA;
    cv::Rect res;
    fsr[cv::format("scale%d_A", int(k))] >> A;
    fsr[cv::format("scale%d_AA", int(k))] >> AA;
    fsr[cv::format("scale%d_resolution", int(k))] >> res;
    // Columns of A are meant to be orthonormal; report the worst deviation and non-finite ones.
    double worst = 0;
    int bad = 0;
    for (int c = 0; c < A.cols; ++c) {
      const double nrm = cv::norm(A.col(c));
      if (!std::isfinite(nrm))
        ++bad;
      else
        worst = std::max(worst, std::abs(nrm - 1.0));
    }
    std::printf(
        "  scale %g: texture frame %dx%d, %d pixels, A %d cols (non-finite %d, max |norm-1| "
        "%.3g), AA %d cols\n",
        scales[k], res.width, res.height, A.rows, A.cols, bad, worst, AA.cols);
  }
  std::printf("  detector box relation dx %.3f dy %.3f width %.3f from %zu detections\n", rel.dx,
              rel.dy, rel.width, relations.size());
  std::printf("  training time %.1f s\n", train_seconds);
  return 0;
}

// ------------------------------------------------------------------------------------------ fit

int fit(ArgList& args) {
  std::string model_path, csv, fraction = "", test_set = "all", points_out;
  int n_iter = -1, m = -1, n = -1, scale_idx = 0;
  std::vector<std::string> inputs;
  while (!args.empty()) {
    const std::string a = args.next();
    if (a == "--model")
      model_path = args.value(a);
    else if (a == "--csv")
      csv = args.value(a);
    else if (a == "--fraction")
      fraction = args.value(a);
    else if (a == "--test-set")
      test_set = args.value(a);
    else if (a == "--n-iter")
      n_iter = args.integer(a);
    else if (a == "--m")
      m = args.integer(a);
    else if (a == "--n")
      n = args.integer(a);
    else if (a == "--scale-idx")
      scale_idx = args.integer(a);
    else if (a == "--points-out")
      points_out = args.value(a);
    else if (a.rfind("--", 0) == 0)
      throw UsageError("unknown option " + a);
    else
      inputs.push_back(a);
  }
  if (model_path.empty() || csv.empty()) throw UsageError("fit needs --model and --csv");
  const std::vector<std::string> images = imagesOf(inputs);
  if (!points_out.empty()) fs::create_directories(points_out);

  // The model: OpenCV's records plus ours.
  if (!fs::is_regular_file(model_path)) throw Error(model_path, "no such model file");
  cv::FileStorage fsr;
  try {
    fsr.open(model_path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw Error(model_path, std::string("not a readable OpenCV model file: ") + e.what());
  }
  if (!fsr.isOpened() || fsr["s0"].empty() || fsr["AAM_tri"].empty() || fsr["scales"].empty())
    throw Error(model_path, "not a FacemarkAAM model (no s0 / AAM_tri / scales records)");
  std::vector<float> scales;
  fsr["scales"] >> scales;
  if (scale_idx < 0 || scale_idx >= static_cast<int>(scales.size()))
    throw UsageError("--scale-idx " + std::to_string(scale_idx) + ": the model has " +
                     std::to_string(scales.size()) + " scales");
  std::vector<int> subset;
  fsr["aam25d_points"] >> subset;
  std::vector<double> relv;
  fsr["aam25d_box_relation"] >> relv;
  BoxRelation rel = defaultBoxRelation("haar");
  if (relv.size() == 3) rel = {relv[0], relv[1], relv[2]};
  fsr.release();

  cv::face::FacemarkAAM::Params params;  // fitting uses m, n, n_iter
  params.verbose = false;
  params.save_model = false;
  if (n_iter > 0) params.n_iter = n_iter;
  if (m > 0) params.m = m;
  if (n > 0) params.n = n;
  cv::Ptr<cv::face::FacemarkAAM> aam = cv::face::FacemarkAAM::create(params);
  aam->loadModel(model_path);
  cv::face::FacemarkAAM::Data data;
  aam->getData(&data);
  const std::vector<cv::Point2f>& s0 = data.s0;
  if (subset.empty())
    for (size_t i = 0; i < s0.size(); ++i) subset.push_back(static_cast<int>(i));
  if (subset.size() != s0.size())
    throw Error(model_path, "aam25d_points lists " + std::to_string(subset.size()) +
                                " points, the model has " + std::to_string(s0.size()));
  const Bounds b0 = boundsOf(s0);

  const HaarFaceDetector detector;
  std::ostringstream rows;
  rows << "algorithm,fraction,test_set,image,rms_px,status,iterations,seconds\n";
  ProgressLine progress("opencv-aam fit");
  int done = 0, ok = 0, within = 0;
  for (const std::string& im : images) {
    const Sample truth = sampleOf(im, -1);
    const std::vector<cv::Point2f> gt = toCv(truth.landmarks, subset);
    const cv::Mat image = cv::imread(im, cv::IMREAD_GRAYSCALE);
    if (image.empty()) throw Error(im, "cannot read the image");
    std::string status = "ok", rms_text, iter_text, sec_text;
    const std::vector<cv::Rect> faces = detector.detect(image);
    if (faces.empty()) {
      status = "no_face";
    } else {
      const cv::Rect& box = faces[0];
      const double sigma = rel.width * box.width / std::max(1e-6, b0.width());
      const cv::Point2d target(box.x + 0.5 * box.width + rel.dx * box.width,
                               box.y + 0.5 * box.height + rel.dy * box.width);
      const cv::Point2d c0 = b0.centre();
      const cv::Point2f t(static_cast<float>(target.x - sigma * c0.x),
                          static_cast<float>(target.y - sigma * c0.y));
      std::vector<cv::face::FacemarkAAM::Config> conf{cv::face::FacemarkAAM::Config(
          cv::Mat::eye(2, 2, CV_32F), t, static_cast<float>(sigma), scale_idx)};
      std::vector<cv::Rect> rois{box};
      // The output must be a vector of Mat: for the documented vector<vector<Point2f>> output,
      // OpenCV 4.6's _copyVector2Output (facemarkAAM.cpp) resizes each shape to a hard-coded 68
      // points and copies through a temporary header, so any other scheme (IMM's 58) comes back
      // as 68 points at (0,0). The Mat-vector branch reallocates the element itself and keeps
      // the model's point count (see docs/results/opencv-aam.md).
      std::vector<cv::Mat> fitted_mats;
      std::vector<std::vector<cv::Point2f>> fitted;
      const auto t0 = std::chrono::steady_clock::now();
      bool good = false;
      try {
        good = aam->fitConfig(image, rois, fitted_mats, conf);
        for (const cv::Mat& f : fitted_mats) {
          cv::Mat pts = f.reshape(2, static_cast<int>(f.total()));
          if (pts.type() == CV_32FC2)
            fitted.emplace_back(pts.begin<cv::Point2f>(), pts.end<cv::Point2f>());
        }
      } catch (const cv::Exception& e) {
        std::cerr << im << ": FacemarkAAM fit failed: " << e.what() << "\n";
      }
      const double sec = secondsSince(t0);
      std::ostringstream s;
      s << std::setprecision(4) << sec;
      sec_text = s.str();
      iter_text = std::to_string(params.n_iter);
      if (good && fitted.size() == 1 && fitted[0].size() == gt.size()) {
        double sum = 0;
        bool finite = true;
        for (size_t k = 0; k < gt.size(); ++k) {
          const cv::Point2f d = fitted[0][k] - gt[k];
          finite = finite && std::isfinite(d.x) && std::isfinite(d.y);
          sum += double(d.x) * d.x + double(d.y) * d.y;
        }
        const double rms = std::sqrt(sum / gt.size());
        if (finite && std::isfinite(rms)) {
          std::ostringstream r;
          r << std::fixed << std::setprecision(3) << rms;
          rms_text = r.str();
          ++ok;
          if (rms <= 7.5) ++within;
          if (!points_out.empty()) {
            Landmarks2D l;
            for (const auto& p : fitted[0]) l.points.emplace_back(p.x, p.y);
            writePts((fs::path(points_out) / (fs::path(im).stem().string() + ".pts")).string(), l);
          }
        } else {
          status = "failed";
          std::cerr << im << ": FacemarkAAM returned non-finite landmarks\n";
        }
      } else {
        status = "failed";
        std::cerr << im << ": FacemarkAAM fit returned " << (good ? "true" : "false") << " with "
                  << fitted.size() << " shapes of " << (fitted.empty() ? 0 : fitted[0].size())
                  << " points (expected 1 of " << gt.size() << ")\n";
      }
    }
    rows << "opencv-aam," << fraction << "," << test_set << "," << fs::path(im).filename().string()
         << "," << rms_text << "," << status << "," << iter_text << "," << sec_text << "\n";
    progress.update(++done, static_cast<int>(images.size()));
  }
  progress.finish();
  const std::string text = rows.str();
  writeFileAtomically(csv, [&](std::ostream& o) { o << text; });
  std::printf("%d images, %d fitted, %d within 7.5 px (%.1f %%); n_iter %d, m %d, n %d -> %s\n",
              done, ok, within, 100.0 * within / std::max(1, done), params.n_iter, params.m,
              params.n, csv.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  aam25d::exitOnVersionFlag("aam25d-eval-opencv-aam", argc, argv);
  return runTool("aam25d-eval-opencv-aam", kUsage, [&] {
    ArgList args(argc, argv);
    if (args.empty()) throw UsageError("missing command (train or fit)");
    const std::string cmd = args.next();
    if (cmd == "train") return train(args);
    if (cmd == "fit") return fit(args);
    if (cmd == "-h" || cmd == "--help") {
      std::cout << kUsage;
      return 0;
    }
    throw UsageError("unknown command '" + cmd + "'");
  });
}
