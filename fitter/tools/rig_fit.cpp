#include "fitter/tools/rig_fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <set>

#include "calib/calibration_io.h"
#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/error.h"
#include "common/image_file.h"
#include "common/progress.h"
#include "datasets/landmark_io.h"
#include "fitter/camera_rescale.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"
#include "fitter/internal/parameter_prior.h"
#include "fitter/rig_start.h"
#include "fitter/tools/fit_options.h"
#include "fitter/tools/fit_output.h"
#include "fitter/tools/fit_summary.h"
#include "fitter/tools/video_run.h"
#include "fitter/tracker.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string stemOf(const std::string& path) { return fs::path(path).stem().string(); }

Json pointsJson(const std::vector<Eigen::Vector2d>& points) {
  Json out = Json::array();
  for (const Eigen::Vector2d& p : points) out.push_back({p.x(), p.y()});
  return out;
}

Json numberOrNull(double x) { return std::isfinite(x) ? Json(x) : Json(); }

// Frames in one view only, as pairFrames names them: the first few, then how many more.
void printPairingWarnings(const std::vector<std::string>& warnings) {
  const size_t shown = std::min<size_t>(warnings.size(), 10);
  for (size_t i = 0; i < shown; ++i)
    std::fprintf(stderr, "aam25d-fit: warning: %s\n", warnings[i].c_str());
  if (warnings.size() > shown)
    std::fprintf(stderr, "aam25d-fit: warning: ... and %zu more frames in one view only\n",
                 warnings.size() - shown);
}

}  // namespace

RigFitOptions rigFitOptionsOf(const Options& o) {
  RigFitOptions rig;
  rig.model_path = o.model_path;
  rig.rig_path = o.rig_path;
  rig.out_dir = o.out_dir;
  rig.views = o.views;
  rig.params = o.params;
  rig.init = o.init;
  rig.detector = o.detector;
  rig.anchor_sd = o.anchor_sd;
  rig.shape_sd = o.shape_sd;
  rig.overlay = o.overlay;
  rig.verbosity = o.verbosity;
  rig.max_frames = o.max_frames;
  rig.resume = o.resume;
  return rig;
}

std::string checkRigCamera(const Camera& rig_camera1, const Camera& model_camera,
                           const std::string& rig_path, const std::string& model_path) {
  const Camera &r = rig_camera1, &m = model_camera;
  if (r.width != m.width || r.height != m.height)
    throw Error(rig_path, "camera 1 is " + sizeText(r.width, r.height) +
                              " but the model's camera (" + model_path + ") is " +
                              sizeText(m.width, m.height) +
                              ": not the rig the model was built with");
  const double differs = std::max(
      {std::abs(r.K(0, 0) - m.K(0, 0)) / m.K(0, 0), std::abs(r.K(1, 1) - m.K(1, 1)) / m.K(1, 1),
       std::abs(r.K(0, 2) - m.K(0, 2)) / m.width, std::abs(r.K(1, 2) - m.K(1, 2)) / m.height});
  char numbers[200];
  std::snprintf(numbers, sizeof numbers,
                " by %.1f %% (focal length %.1f against %.1f px, principal point (%.1f, %.1f) "
                "against (%.1f, %.1f))",
                100 * differs, r.K(0, 0), m.K(0, 0), r.K(0, 2), r.K(1, 2), m.K(0, 2), m.K(1, 2));
  const std::string text =
      "camera 1's intrinsics differ from the model's camera (" + model_path + ")" + numbers;
  if (differs > 0.05)
    throw Error(rig_path, text +
                              ": not the rig the model was built with (fit with that rig's "
                              "calibration, or build a model with this one)");
  if (differs > 0.01) return rig_path + ": " + text + "; fitting through the rig's calibration";
  return "";
}

RigFit::RigFit(const RigFitOptions& options, const Model& model)
    : options_(options), model_(model) {
  const RigFitOptions& o = options_;
  if (o.views.size() < 2)
    throw UsageError("--views needs a folder for each of at least two cameras");
  if (model.is2d())
    throw UsageError("--calib: a 2D AAM has no camera; fit a 2.5D model to a rig's views");
  rig_ = readRig(o.rig_path);
  if (rig_.size() < o.views.size())
    throw Error(o.rig_path, "holds " + std::to_string(rig_.size()) + " cameras but " +
                                std::to_string(o.views.size()) + " views were given (--views)");
  const std::string warning =
      checkRigCamera(rig_.cameras[0], model.camera, o.rig_path, o.model_path);
  if (!warning.empty()) std::fprintf(stderr, "aam25d-fit: warning: %s\n", warning.c_str());
  for (size_t k = 0; k < o.views.size(); ++k)
    views_.push_back(RigView{rig_.cameras[k], rig_.poses[k]});
  try {
    fitter_ = std::make_unique<MultiViewFitter>(model, views_, o.params);
  } catch (const Error& e) {
    throw Error(o.model_path, e.what());
  }

  // "-": a camera of the rig without a view (fitting cameras 1 and 3 of three, say); its
  // frames have no image. The others are all image folders or all videos.
  std::vector<std::string> given;
  std::vector<size_t> camera_of;
  int folders = 0;
  for (size_t k = 0; k < o.views.size(); ++k) {
    if (o.views[k] == "-") continue;
    std::error_code ec;
    if (!fs::exists(o.views[k], ec)) throw Error(o.views[k], "no such folder or video");
    folders += fs::is_directory(o.views[k], ec);
    given.push_back(o.views[k]);
    camera_of.push_back(k);
  }
  if (given.size() < 2)
    throw UsageError(
        "--views needs the image folders or videos of at least two cameras ('-' marks a camera "
        "of the rig without one)");
  if (folders != 0 && folders != static_cast<int>(given.size()))
    throw UsageError("--views: give every camera's image folder or every camera's video, not both");
  videos_ = folders == 0;
  if (videos_) {
    prepareVideos(given);
  } else {
    if (options.resume)
      throw UsageError("--resume continues videos; the rig's views are image folders");
    prepareFolders(given, camera_of);
  }
  const double sigma = std::sqrt(residualVariance(model));
  max_tracked_error_ =
      model.features == FeatureType::kGrey
          ? TrackerParams{}.max_error
          : (sigma > 0 ? TrackerParams{}.feature_max_error_sigmas * sigma : INFINITY);
  if (o.init != InitKind::kLandmarks || videos_) {
    starts_ = std::make_unique<AutomaticStarts>(model, startOptionsOf(o, /*with_detector=*/true));
    // The model's own modes: one view cannot measure the size the multi-view fit adds.
    for (const RigView& view : views_)
      single_.push_back(
          std::make_unique<Fitter>(withView(model, view.camera, view.camera1_to_view), o.params));
  }
}

// --init landmarks: the landmark file beside each view's image or video, read up front.
std::vector<Landmarks2D> RigFit::landmarkFiles(const std::vector<std::string>& sources) const {
  std::vector<Landmarks2D> per_view(sources.size());
  for (size_t k = 0; k < sources.size(); ++k) {
    if (sources[k].empty()) continue;
    const std::optional<std::string> file = findLandmarkFile(sources[k]);
    if (!file)
      throw Error(sources[k], "--init landmarks: no landmark file beside it (" +
                                  stemOf(sources[k]) + ".pts, .json, .dat or .asf)");
    per_view[k] = readLandmarks(*file, model_.vertexCount());
    per_view[k].source = *file;
  }
  return per_view;
}

void RigFit::prepareFolders(const std::vector<std::string>& folders,
                            const std::vector<size_t>& camera_of) {
  const RigFitOptions& o = options_;
  if (o.max_frames) throw UsageError("--frames is for videos; the --views are image folders");
  std::vector<std::string> warnings;
  for (FrameGroup& g : pairFrames(folders, true, &warnings)) {
    FrameGroup all{g.key, std::vector<std::string>(o.views.size())};
    for (size_t j = 0; j < folders.size(); ++j) all.images[camera_of[j]] = g.images[j];
    frames_.push_back(std::move(all));
  }
  printPairingWarnings(warnings);
  if (frames_.empty()) {
    std::string all;
    for (const std::string& v : folders) all += (all.empty() ? "'" : ", '") + v + "'";
    throw Error("the views " + all +
                " share no frame number (frames pair by the trailing number of their file "
                "names): nothing to fit");
  }
  std::set<std::string> stems;
  for (const FrameGroup& g : frames_) {
    const auto first = std::find_if(g.images.begin(), g.images.end(),
                                    [](const std::string& s) { return !s.empty(); });
    frame_stems_.push_back(stemOf(*first));
    if (!stems.insert(frame_stems_.back()).second)
      throw Error(*first, "two frames would both be written as '" + frame_stems_.back() +
                              ".json' in the output folder");
  }
  if (o.init == InitKind::kLandmarks)
    for (const FrameGroup& g : frames_) start_landmarks_.push_back(landmarkFiles(g.images));
}

// Videos pair by frame index; views of different lengths are fitted as far as the shortest.
void RigFit::prepareVideos(const std::vector<std::string>& videos) {
  const RigFitOptions& o = options_;
  std::vector<std::pair<std::string, int>> counts;
  for (size_t k = 0; k < o.views.size(); ++k) {
    if (o.views[k] == "-") continue;
    cv::VideoCapture cap;
    cv::Mat first;
    try {
      if (!cap.open(o.views[k]) || !cap.read(first) || first.empty())
        throw Error(o.views[k], "is neither an image folder nor a video OpenCV can read");
    } catch (const cv::Exception&) {
      throw Error(o.views[k], "is neither an image folder nor a video OpenCV can read");
    }
    checkSize(first, k, o.views[k]);
    counts.emplace_back(o.views[k], static_cast<int>(cap.get(cv::CAP_PROP_FRAME_COUNT)));
  }
  video_path_ = videos.front();
  video_stem_ = stemOf(video_path_);
  for (size_t k = 0; k < o.views.size(); ++k) video_frames_.push_back(nullptr);
  for (size_t k = 0, c = 0; k < o.views.size(); ++k)
    if (o.views[k] != "-") video_frames_[k] = counts[c++].second;
  for (size_t i = 1; i < counts.size(); ++i)
    if (counts[i].second != counts[0].second)
      std::fprintf(stderr,
                   "aam25d-fit: warning: '%s' has %d frames and '%s' %d: the views pair by frame "
                   "index, as far as the shortest\n",
                   counts[0].first.c_str(), counts[0].second, counts[i].first.c_str(),
                   counts[i].second);
  if (o.init == InitKind::kLandmarks) {
    std::vector<std::string> sources(o.views.size());
    for (size_t k = 0; k < o.views.size(); ++k)
      if (o.views[k] != "-") sources[k] = o.views[k];
    start_landmarks_.push_back(landmarkFiles(sources));
  }
  // --resume: the run in the output folder must be this one's (checked before anything is
  // written, as a one-view video's).
  if (o.resume) {
    video_state_ = storedRunState(VideoRunFiles(o.out_dir, video_stem_), video_path_, o.out_dir,
                                  videoRunIdentity());
  }
}

Summary RigFit::run() {
  const fs::path out(options_.out_dir);
  for (size_t k = 0; k < views_.size(); ++k) {
    const fs::path dir = out / ("view" + std::to_string(k + 1));
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir, ec)) throw Error(dir.string(), "cannot create the folder");
  }
  Summary counts;
  if (videos_) {
    runVideos(&counts);
    return counts;
  }
  ProgressLine progress("fitting the rig's frames", options_.verbosity == 0);
  for (size_t i = 0; i < frames_.size(); ++i) {
    throwIfInterrupted();
    fitFrame(frames_[i], i, &counts);
    progress.update(static_cast<int>(i + 1), static_cast<int>(frames_.size()));
  }
  progress.finish();
  return counts;
}

std::vector<cv::Mat> RigFit::readFrame(const FrameGroup& group) const {
  std::vector<cv::Mat> images(views_.size());
  for (size_t k = 0; k < views_.size(); ++k) {
    if (group.images[k].empty()) continue;
    images[k] = readImageFile(group.images[k]);
    checkSize(images[k], k, group.images[k]);
  }
  return images;
}

void RigFit::checkSize(const cv::Mat& image, size_t k, const std::string& source) const {
  const Camera& c = views_[k].camera;
  if (image.cols != c.width || image.rows != c.height)
    throw Error(source, "is " + sizeText(image.cols, image.rows) + " but camera " +
                            std::to_string(k + 1) + " of " + options_.rig_path + " is " +
                            sizeText(c.width, c.height));
}

RigFit::FrameFit RigFit::fitViews(const std::vector<cv::Mat>& images,
                                  const std::vector<Landmarks2D>* landmark_files,
                                  const std::optional<InitialEstimate>& previous) const {
  const size_t K = views_.size();
  FrameFit out;
  out.views = Json::array();
  for (size_t k = 0; k < K; ++k) out.views.push_back({{"camera", k + 1}});
  if (previous) {  // a tracked video frame: from the previous frame's fit
    out.result = fitter_->fit(images, *previous);
    out.init = "tracked";
    out.tried = 1;
    out.fitted = true;
    return out;
  }

  // Each view's landmarks for the start: the landmark files, or the view's own one-view fit
  // from its automatic start.
  std::vector<std::vector<Eigen::Vector2d>> landmarks(K);
  std::vector<double> view_fit_error(K, NAN);
  std::vector<std::optional<InitialEstimate>> view_fit(K), view_start(K);  // in view k's frame
  for (size_t k = 0; k < K; ++k) {
    Json& v = out.views[k];
    if (images[k].empty()) {
      v["start"] = nullptr;
    } else if (landmark_files) {
      landmarks[k] = (*landmark_files)[k].points;
      v["start"] = "landmarks";
    } else {
      // As a one-view image fit starts: every box found or nearly found, the best fit kept.
      const std::optional<AutomaticStarts::Found> found = starts_->fit(*single_[k], images[k]);
      v["start"] = found ? found->origin.init : "no_face";
      if (found) {
        view_start[k] = found->start;
        const FitResult& one = found->fit;
        v["view_fit"] = {{"status", fitStatusName(one.status)},
                         {"iterations", one.iterations},
                         {"error", one.error}};
        if (one.status != FitStatus::kDiverged) {
          landmarks[k] = one.landmarks;
          view_fit_error[k] = one.error;
          view_fit[k] = InitialEstimate{one.head_pose.pdm_to_camera, one.p, {}};
        }
      }
    }
  }

  // The starts to try, best first: the landmarks of the views whose own fits look right (an
  // error within twice the best view's) triangulated; the best view's fit carried through the
  // rig; a view's start. A multi-view fit that ends with more than 1.5 times the best view's
  // own error is taken as caught in a wrong minimum, and the next start is tried; the fit of
  // lowest error is kept.
  size_t best = K;
  for (size_t k = 0; k < K; ++k)
    if (view_fit[k] && (best == K || view_fit_error[k] < view_fit_error[best])) best = k;
  std::vector<std::pair<InitialEstimate, std::string>> candidates;
  if (!landmark_files && best < K)
    for (size_t k = 0; k < K; ++k)
      if (!view_fit[k] || view_fit_error[k] > 2 * view_fit_error[best]) landmarks[k].clear();
  const int with = static_cast<int>(
      std::count_if(landmarks.begin(), landmarks.end(), [](const auto& l) { return !l.empty(); }));
  if (with >= 2)
    candidates.emplace_back(startFromViewLandmarks(fitter_->viewModel(0), views_, landmarks),
                            "triangulated");
  if (best < K)
    candidates.emplace_back(startInCamera1(*view_fit[best], views_[best]),
                            "view " + std::to_string(best + 1) + "'s fit");
  for (size_t k = 0; k < K && candidates.empty(); ++k)
    if (view_start[k])
      candidates.emplace_back(startInCamera1(*view_start[k], views_[k]),
                              "view " + std::to_string(k + 1) + "'s start");

  auto worse = [](const MultiViewFitResult& a, const MultiViewFitResult& b) {
    const bool a_lost = a.fit.status == FitStatus::kDiverged;
    const bool b_lost = b.fit.status == FitStatus::kDiverged;
    return a_lost != b_lost ? a_lost : a.fit.error > b.fit.error;
  };
  // Where no two views' landmarks triangulate (the other views found no face), the best view's
  // fit is tried nearer and farther along camera 1's rays, grown or shrunk alike: its depth is
  // what one view gets wrong (by about the spread of face sizes, 5 %).
  if (with < 2 && best < K && fitter_->fitsSize()) {
    const auto view_fit_start = candidates.front();  // copied: the list grows
    for (const double ratio : {0.95, 1.05, 0.9, 1.1})
      candidates.emplace_back(startAtDepth(fitter_->viewModel(0), view_fit_start.first, ratio),
                              view_fit_start.second + " at " +
                                  std::to_string(std::lround(100 * ratio)) + " % of its distance");
  }
  for (const auto& [candidate, kind] : candidates) {
    MultiViewFitResult attempt = fitter_->fit(images, candidate);
    if (++out.tried == 1 || worse(out.result, attempt)) {
      out.result = std::move(attempt);
      out.init = kind;
    }
    const bool lost = out.result.fit.status == FitStatus::kDiverged ||
                      (best < K && out.result.fit.error > 1.5 * view_fit_error[best]);
    if (!lost) break;
  }
  out.fitted = !candidates.empty();
  return out;
}

FitRecord RigFit::recordOf(const FrameFit& f, const std::string& image) const {
  FitRecord record;
  record.image = image;
  record.image_size = cv::Size(views_[0].camera.width, views_[0].camera.height);
  record.camera = views_[0].camera;
  record.camera_source = options_.rig_path;
  record.init = f.fitted ? f.init : "none";
  if (f.fitted) {
    record.fit = f.result.fit;
  } else {
    record.fit.status = FitStatus::kNoFace;
    record.fit.algorithm = options_.params.algorithm;
    record.fit.message = "no face detected in any view";
  }
  return record;
}

Json RigFit::frameJson(const FrameFit& f, const FitRecord& record, const std::string& key,
                       const std::vector<std::string>& sources,
                       const std::vector<cv::Mat>& images) const {
  Json views = f.views;
  const MultiViewFitResult& r = f.result;
  for (size_t k = 0; k < views_.size(); ++k) {
    Json& v = views[k];
    v["image"] = sources[k].empty() ? Json() : Json(sources[k]);
    v["status"] = images[k].empty() ? "no_image" : f.fitted ? "fitted" : "no_face";
    v["landmarks"] = f.fitted ? pointsJson(r.view_landmarks[k]) : Json::array();
    v["error"] = f.fitted ? numberOrNull(r.view_error[k]) : Json();
    if (f.fitted && r.view_lambda[k].size())
      v["lambda"] = std::vector<double>(r.view_lambda[k].data(),
                                        r.view_lambda[k].data() + r.view_lambda[k].size());
  }
  Json j = fitRecordJson(record);
  if (record.frame < 0) j["frame"] = key;  // a video's frame index is the record's own
  j["rig"] = options_.rig_path;
  j["start"] = f.fitted ? Json(f.init) : Json();
  j["starts_tried"] = f.tried;
  j["size_ratio"] = f.fitted && fitter_->fitsSize() ? Json(r.size_ratio) : Json();
  j["views"] = std::move(views);
  return j;
}

std::string RigFit::viewFolder(size_t k) const {
  return (fs::path(options_.out_dir) / ("view" + std::to_string(k + 1))).string();
}

FitRecord RigFit::viewRecord(const FitRecord& record, double view_error, size_t k) const {
  // The fit as view k sees it: its landmarks, the shape in its camera's frame.
  const Model& seen = fitter_->viewModel(static_cast<int>(k));
  FitRecord in_view = record;
  const RigidTransform offset = model_.base_pose.inverse() * record.fit.head_pose.pdm_to_camera;
  const FitResult d = describeFit(seen, record.fit.p, seen.base_pose * offset);
  in_view.fit.landmarks = d.landmarks;
  in_view.fit.shape_camera = d.shape_camera;
  in_view.fit.head_pose = d.head_pose;
  in_view.fit.error = view_error;
  in_view.camera = views_[k].camera;
  return in_view;
}

void RigFit::writeViewLandmarks(const FrameFit& f, const FitRecord& record, size_t k,
                                const std::string& pts) const {
  if (!f.fitted) {
    std::error_code ec;
    fs::remove(pts, ec);  // a stale fit of an earlier run would contradict the JSON
    return;
  }
  Landmarks2D points = fitLandmarks(model_, record.fit);
  points.points = f.result.view_landmarks[k];
  writePts(pts, points);
}

void RigFit::count(const FitRecord& record, Summary* summary) const {
  summary->add(record);
  if (options_.verbosity >= 2) printRecordLine(record);
}

void RigFit::fitFrame(const FrameGroup& group, size_t index, Summary* counts) {
  const std::vector<cv::Mat> images = readFrame(group);
  const Clock::time_point t0 = Clock::now();
  FrameFit f;
  try {
    f = fitViews(images, start_landmarks_.empty() ? nullptr : &start_landmarks_[index], {});
  } catch (const Error& e) {  // the landmark files do not triangulate
    throw Error(frame_stems_[index], e.what());
  }
  const std::string first = *std::find_if(group.images.begin(), group.images.end(),
                                          [](const std::string& s) { return !s.empty(); });
  FitRecord record = recordOf(f, first);
  record.time_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  for (size_t k = 0; k < views_.size(); ++k) {
    if (images[k].empty()) continue;
    const std::string stem = stemOf(group.images[k]);
    writeViewLandmarks(f, record, k, (fs::path(viewFolder(k)) / (stem + ".pts")).string());
    if (options_.overlay && f.fitted)
      writeImageFile((fs::path(viewFolder(k)) / (stem + "_overlay.png")).string(),
                     drawFitOverlay(images[k], fitter_->viewModel(static_cast<int>(k)),
                                    viewRecord(record, f.result.view_error[k], k)));
  }
  writeJsonFile((fs::path(options_.out_dir) / (frame_stems_[index] + ".json")).string(),
                frameJson(f, record, group.key, group.images, images));
  count(record, counts);
}

}  // namespace aam25d
