#include "fitter/tools/rig_fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "calib/calibration_io.h"
#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/error.h"
#include "common/progress.h"
#include "datasets/landmark_io.h"
#include "fitter/camera_rescale.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"
#include "fitter/rig_start.h"
#include "fitter/tools/fit_output.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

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
  char text[320];
  std::snprintf(text, sizeof text,
                "camera 1's intrinsics differ from the model's camera (%s) by %.1f %% (focal "
                "length %.1f against %.1f px, principal point (%.1f, %.1f) against (%.1f, %.1f))",
                model_path.c_str(), 100 * differs, r.K(0, 0), m.K(0, 0), r.K(0, 2), r.K(1, 2),
                m.K(0, 2), m.K(1, 2));
  if (differs > 0.05)
    throw Error(rig_path, std::string(text) +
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
  // frames have no image.
  std::vector<std::string> folders;
  std::vector<size_t> camera_of;
  for (size_t k = 0; k < o.views.size(); ++k) {
    if (o.views[k] == "-") continue;
    std::error_code ec;
    if (fs::exists(o.views[k], ec) && !fs::is_directory(o.views[k], ec))
      throw Error(o.views[k], "is not a folder: --views takes one image folder per camera");
    folders.push_back(o.views[k]);
    camera_of.push_back(k);
  }
  if (folders.size() < 2)
    throw UsageError(
        "--views needs image folders of at least two cameras ('-' marks a camera "
        "of the rig without one)");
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

  if (o.init == InitKind::kLandmarks) {
    for (const FrameGroup& g : frames_) {
      std::vector<Landmarks2D> per_view(g.images.size());
      for (size_t k = 0; k < g.images.size(); ++k) {
        if (g.images[k].empty()) continue;
        const std::optional<std::string> file = findLandmarkFile(g.images[k]);
        if (!file)
          throw Error(g.images[k], "--init landmarks: no landmark file beside it (" +
                                       stemOf(g.images[k]) + ".pts, .json, .dat or .asf)");
        per_view[k] = readLandmarks(*file, model.vertexCount());
        per_view[k].source = *file;
      }
      start_landmarks_.push_back(std::move(per_view));
    }
  } else {
    starts_ = std::make_unique<AutomaticStarts>(model, o.init, o.detector, o.anchor_sd, false);
    // The model's own modes: one view cannot measure the size the multi-view fit adds.
    for (const RigView& view : views_)
      single_.push_back(
          std::make_unique<Fitter>(withView(model, view.camera, view.camera1_to_view), o.params));
  }
}

RigFitCounts RigFit::run() {
  const fs::path out(options_.out_dir);
  for (size_t k = 0; k < views_.size(); ++k) {
    const fs::path dir = out / ("view" + std::to_string(k + 1));
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir, ec)) throw Error(dir.string(), "cannot create the folder");
  }
  RigFitCounts counts;
  ProgressLine progress("fitting the rig's frames", options_.verbosity == 0);
  for (size_t i = 0; i < frames_.size(); ++i) {
    throwIfInterrupted();
    fitFrame(frames_[i], i, &counts);
    progress.update(static_cast<int>(i + 1), static_cast<int>(frames_.size()));
  }
  progress.finish();
  return counts;
}

void RigFit::fitFrame(const FrameGroup& group, size_t index, RigFitCounts* counts) {
  const RigFitOptions& o = options_;
  const size_t K = views_.size();
  std::vector<cv::Mat> images(K);
  for (size_t k = 0; k < K; ++k) {
    if (group.images[k].empty()) continue;
    images[k] = readImage(group.images[k]);
    const Camera& c = views_[k].camera;
    if (images[k].cols != c.width || images[k].rows != c.height)
      throw Error(group.images[k], "is " + sizeText(images[k].cols, images[k].rows) +
                                       " but camera " + std::to_string(k + 1) + " of " +
                                       o.rig_path + " is " + sizeText(c.width, c.height));
  }
  const Clock::time_point t0 = Clock::now();

  // Each view's landmarks for the start: the landmark files, or the view's own one-view fit
  // from its automatic start.
  Json view_json = Json::array();
  std::vector<std::vector<Eigen::Vector2d>> landmarks(K);
  std::vector<double> view_fit_error(K, NAN);
  std::vector<std::optional<InitialEstimate>> view_fit(K), view_start(K);  // in view k's frame
  for (size_t k = 0; k < K; ++k) {
    Json v = {{"camera", k + 1},
              {"image", group.images[k].empty() ? Json() : Json(group.images[k])}};
    if (images[k].empty()) {
      v["start"] = nullptr;
    } else if (o.init == InitKind::kLandmarks) {
      landmarks[k] = start_landmarks_[index][k].points;
      v["start"] = "landmarks";
    } else {
      StartOrigin origin;
      view_start[k] = starts_->find(single_[k]->model(), images[k], &origin);
      v["start"] = view_start[k] ? origin.init : "no_face";
      if (view_start[k]) {
        const FitResult one = single_[k]->fit(images[k], *view_start[k]);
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
    view_json.push_back(std::move(v));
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
  if (o.init != InitKind::kLandmarks && best < K)
    for (size_t k = 0; k < K; ++k)
      if (!view_fit[k] || view_fit_error[k] > 2 * view_fit_error[best]) landmarks[k].clear();
  const int with = static_cast<int>(
      std::count_if(landmarks.begin(), landmarks.end(), [](const auto& l) { return !l.empty(); }));
  if (with >= 2) {
    try {
      candidates.emplace_back(startFromViewLandmarks(fitter_->viewModel(0), views_, landmarks),
                              "triangulated");
    } catch (const Error& e) {
      const std::string where =
          o.init == InitKind::kLandmarks ? start_landmarks_[index][0].source : group.images[0];
      throw Error(where.empty() ? group.key : where, e.what());
    }
  }
  if (best < K)
    candidates.emplace_back(startInCamera1(*view_fit[best], views_[best]),
                            "view " + std::to_string(best + 1) + "'s fit");
  for (size_t k = 0; k < K && candidates.empty(); ++k)
    if (view_start[k])
      candidates.emplace_back(startInCamera1(*view_start[k], views_[k]),
                              "view " + std::to_string(k + 1) + "'s start");

  FitRecord record;
  record.image = *std::find_if(group.images.begin(), group.images.end(),
                               [](const std::string& s) { return !s.empty(); });
  record.image_size = cv::Size(views_[0].camera.width, views_[0].camera.height);
  record.camera = views_[0].camera;
  record.camera_source = o.rig_path;
  record.init = "none";
  const bool start = !candidates.empty();
  MultiViewFitResult r;
  auto worse = [](const MultiViewFitResult& a, const MultiViewFitResult& b) {
    const bool a_lost = a.fit.status == FitStatus::kDiverged;
    const bool b_lost = b.fit.status == FitStatus::kDiverged;
    return a_lost != b_lost ? a_lost : a.fit.error > b.fit.error;
  };
  int tried = 0;
  for (const auto& [candidate, kind] : candidates) {
    MultiViewFitResult attempt = fitter_->fit(images, candidate);
    ++tried;
    if (tried == 1 || worse(r, attempt)) {
      r = std::move(attempt);
      record.init = kind;
    }
    const bool lost = r.fit.status == FitStatus::kDiverged ||
                      (best < K && r.fit.error > 1.5 * view_fit_error[best]);
    if (!lost) break;
  }
  if (start) {
    record.fit = r.fit;
  } else {
    record.fit.status = FitStatus::kNoFace;
    record.fit.algorithm = o.params.algorithm;
    record.fit.message = "no face detected in any view";
  }
  record.time_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

  const fs::path out(o.out_dir);
  for (size_t k = 0; k < K; ++k) {
    Json& v = view_json[k];
    v["status"] = images[k].empty() ? "no_image" : start ? "fitted" : "no_face";
    v["landmarks"] = start ? pointsJson(r.view_landmarks[k]) : Json::array();
    v["error"] = start ? numberOrNull(r.view_error[k]) : Json();
    if (start && r.view_lambda[k].size())
      v["lambda"] = std::vector<double>(r.view_lambda[k].data(),
                                        r.view_lambda[k].data() + r.view_lambda[k].size());
    if (images[k].empty()) continue;
    const fs::path dir = out / ("view" + std::to_string(k + 1));
    const std::string pts = (dir / (stemOf(group.images[k]) + ".pts")).string();
    if (!start) {
      std::error_code ec;
      fs::remove(pts, ec);  // a stale fit of an earlier run would contradict the JSON
      continue;
    }
    Landmarks2D points = fitLandmarks(model_, record.fit);
    points.points = r.view_landmarks[k];
    writePts(pts, points);
    if (o.overlay) {
      // The fit as this view sees it: its landmarks, the shape in its camera's frame.
      const Model& seen = fitter_->viewModel(static_cast<int>(k));
      FitRecord in_view = record;
      const RigidTransform offset = model_.base_pose.inverse() * record.fit.head_pose.pdm_to_camera;
      const FitResult d = describeFit(seen, record.fit.p, seen.base_pose * offset);
      in_view.fit.landmarks = d.landmarks;
      in_view.fit.shape_camera = d.shape_camera;
      in_view.fit.head_pose = d.head_pose;
      in_view.fit.error = r.view_error[k];
      in_view.camera = views_[k].camera;
      writeImageFile((dir / (stemOf(group.images[k]) + "_overlay.png")).string(),
                     drawFitOverlay(images[k], seen, in_view));
    }
  }
  Json j = fitRecordJson(record);
  j["frame"] = group.key;
  j["rig"] = o.rig_path;
  j["start"] = start ? Json(record.init) : Json();
  j["starts_tried"] = tried;
  j["size_ratio"] = start && fitter_->fitsSize() ? Json(r.size_ratio) : Json();
  j["views"] = std::move(view_json);
  writeJsonFile((out / (frame_stems_[index] + ".json")).string(), j);

  ++counts->frames;
  switch (record.fit.status) {
    case FitStatus::kNoFace:
      ++counts->no_face;
      break;
    case FitStatus::kConverged:
      ++counts->converged;
      break;
    case FitStatus::kIterationLimit:
      ++counts->iteration_limit;
      break;
    case FitStatus::kDiverged:
      ++counts->diverged;
      break;
  }
  if (record.fit.status != FitStatus::kNoFace) {
    counts->iterations += record.fit.iterations;
    counts->time_ms += record.time_ms;
  }
  if (o.verbosity >= 2)
    std::printf("frame %s: %s, %d iterations, error %.2f, start %s, %.1f ms\n", group.key.c_str(),
                fitStatusName(record.fit.status).c_str(), record.fit.iterations, record.fit.error,
                record.init.c_str(), record.time_ms);
}

}  // namespace aam25d
