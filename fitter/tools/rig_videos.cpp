// A rig's synchronised videos (RigFit's video half): every frame fitted in all its views at
// once, tracked from the frame before, in the run files of fitter/tools/video_run.h, the same
// lifecycle as a one-view video's (stopped by a signal, continued by --resume).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/progress.h"
#include "common/record_file.h"
#include "fitter/tools/fit_options.h"
#include "fitter/tools/fit_output.h"
#include "fitter/tools/rig_fit.h"
#include "fitter/tools/video_run.h"

namespace aam25d {

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string canonical(const std::string& path) {
  std::error_code ec;
  return fs::weakly_canonical(path, ec).string();
}

}  // namespace

// Per view, the overlay video being written (a temporary until the run ends or stops).
struct RigFit::ViewOverlays {
  std::vector<cv::VideoWriter> writers;
  std::vector<std::string> tmp;
  double fps = 25;

  void write(const std::string& folder, const std::string& stem, size_t k, const cv::Mat& picture) {
    if (!writers[k].isOpened()) {
      tmp[k] = (fs::path(folder) / ("." + stem + "_overlay.tmp.mp4")).string();
      writers[k].open(tmp[k], cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, picture.size());
      if (!writers[k].isOpened()) throw Error(tmp[k], "cannot open an mp4v video writer");
    }
    writers[k].write(picture);
  }

  // Renamed into place: a stopped run's overlays hold its finished frames.
  void finish(const std::vector<std::string>& finals) {
    for (size_t k = 0; k < writers.size(); ++k)
      if (writers[k].isOpened()) {
        writers[k].release();
        std::error_code ec;
        fs::rename(tmp[k], finals[k], ec);
        if (ec) throw Error(tmp[k], "cannot rename the overlay: " + ec.message());
      }
  }
};

bool RigFit::acceptable(const FrameFit& f) const {
  return f.fitted && f.result.fit.status != FitStatus::kDiverged &&
         f.result.fit.error <= max_tracked_error_;
}

Json RigFit::videoRunIdentity() const {
  const RigFitOptions& o = options_;
  Json identity =
      runIdentityOf(o.model_path, o.params, startOptionsOf(o, true), o.max_frames);
  char checksum[16];
  std::snprintf(checksum, sizeof checksum, "%08x", recordFileChecksum(o.rig_path));
  identity["rig"] = canonical(o.rig_path);
  identity["rig_checksum"] = checksum;
  Json videos = Json::array();
  for (const std::string& v : o.views) videos.push_back(v == "-" ? Json() : Json(canonical(v)));
  identity["videos"] = videos;
  identity["video_frames"] = video_frames_;
  return identity;
}

// One frame of every view (an empty image for a view without a video); false at the end of
// the shortest video.
bool RigFit::readVideoFrame(std::vector<cv::VideoCapture>& caps, int index,
                            std::vector<cv::Mat>* images) const {
  images->assign(caps.size(), cv::Mat());
  for (size_t k = 0; k < caps.size(); ++k) {
    if (!caps[k].isOpened()) continue;
    if (!caps[k].read((*images)[k]) || (*images)[k].empty()) return false;
    checkSize((*images)[k], k, options_.views[k] + " frame " + std::to_string(index));
  }
  return true;
}

// A finished frame's overlay in each view: the fit as that view saw it.
void RigFit::drawVideoOverlays(const std::vector<cv::Mat>& images, const FitRecord& record,
                               const std::vector<double>& view_error, bool fitted,
                               ViewOverlays* overlays) const {
  for (size_t k = 0; k < views_.size(); ++k) {
    if (images[k].empty()) continue;
    const cv::Mat picture = fitted
                                ? drawFitOverlay(images[k], fitter_->viewModel(static_cast<int>(k)),
                                                 viewRecord(record, view_error[k], k))
                                : drawFitOverlay(images[k], model_, record);
    overlays->write(viewFolder(k), video_stem_, k, picture);
  }
}

// The start of the frame after `record`: its pose, shape and view 1's appearance, unless the
// frame was lost (the next one is then started afresh in every view).
std::optional<InitialEstimate> RigFit::trackedStart(const FitRecord& record,
                                                    const Eigen::VectorXd& lambda) const {
  if (record.lost) return std::nullopt;
  return InitialEstimate{record.fit.head_pose.pdm_to_camera, record.fit.p, lambda};
}

// A partial run's finished frames: counted, their overlays drawn again, the videos read past
// them; the start of the next frame.
std::optional<InitialEstimate> RigFit::replayVideoFrames(VideoRun& run,
                                                         std::vector<cv::VideoCapture>& caps,
                                                         ViewOverlays* overlays, Summary* counts) {
  std::optional<InitialEstimate> previous;
  std::vector<cv::Mat> images;
  run.replay(
      [&](const Json& j) {
        const int index = run.frames();
        if (!readVideoFrame(caps, index, &images))
          throw Error(video_path_, "ends before frame " + std::to_string(index) +
                                       ", which its partial run's log holds");
        FitRecord record;
        std::vector<double> view_error(views_.size(), 0.0);
        Eigen::VectorXd lambda;
        try {
          record = fitRecordFromJson(j);
          const Json& views = j.at("views");
          for (size_t k = 0; k < views_.size(); ++k)
            if (views.at(k).value("error", Json()).is_number())
              view_error[k] = views.at(k).at("error").get<double>();
          if (views.at(0).contains("lambda")) {
            const std::vector<double> l = views.at(0).at("lambda").get<std::vector<double>>();
            lambda =
                Eigen::Map<const Eigen::VectorXd>(l.data(), static_cast<Eigen::Index>(l.size()));
          }
        } catch (const std::exception& e) {
          throw Error(run.files().log, "frame " + std::to_string(index) + ": " + e.what());
        }
        count(record, counts);
        if (record.redetected) ++counts->redetections;
        if (options_.overlay)
          drawVideoOverlays(images, record, view_error, !j.at("start").is_null(), overlays);
        previous = trackedStart(record, lambda);
      },
      options_.verbosity >= 1);
  return previous;
}

// One tracked frame of every view: from the previous frame where there is one (afresh in every
// view when that fit is lost), its outputs written and its record appended to the run.
void RigFit::trackVideoFrame(const std::vector<cv::Mat>& images, VideoRun& run,
                             std::optional<InitialEstimate>* previous, ViewOverlays* overlays,
                             double fps, Summary* counts) {
  const int index = run.frames();
  const Clock::time_point t0 = Clock::now();
  // Frame 0 from the landmark files beside the videos, when given.
  FrameFit f = fitViews(
      images, index == 0 && !start_landmarks_.empty() ? &start_landmarks_[0] : nullptr, *previous);
  bool redetected = false;
  if (*previous && !acceptable(f)) {
    f = fitViews(images, nullptr, {});
    redetected = true;
  }
  FitRecord record = recordOf(f, video_path_);
  record.frame = index;
  record.frame_time_s = fps > 0 ? index / fps : -1;
  record.redetected = redetected;
  record.lost = !acceptable(f);
  record.time_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  *previous = trackedStart(record, f.fitted ? f.result.view_lambda[0] : Eigen::VectorXd());
  std::vector<std::string> sources(views_.size());
  for (size_t k = 0; k < views_.size(); ++k) {
    if (images[k].empty()) continue;
    sources[k] = options_.views[k];
    writeViewLandmarks(
        f, record, k,
        (fs::path(viewFolder(k)) / (frameName(video_stem_, index) + ".pts")).string());
  }
  if (options_.overlay)
    drawVideoOverlays(images, record,
                      f.fitted ? f.result.view_error : std::vector<double>(views_.size(), 0.0),
                      f.fitted, overlays);
  run.append(frameJson(f, record, std::to_string(index), sources, images));
  count(record, counts);
  if (redetected) ++counts->redetections;
}

void RigFit::runVideos(Summary* counts) {
  const RigFitOptions& o = options_;
  if (video_state_.kind == RunState::kComplete) {
    counts->addJson(video_state_.stored.at("summary"));
    warnRunComplete(video_path_, o.out_dir, counts->records());
    return;
  }
  const size_t K = views_.size();
  std::vector<cv::VideoCapture> caps(K);
  double fps = 0;
  for (size_t k = 0; k < K; ++k) {
    if (o.views[k] == "-") continue;
    if (!caps[k].open(o.views[k])) throw Error(o.views[k], "cannot open the video");
    if (fps <= 0) fps = caps[k].get(cv::CAP_PROP_FPS);
  }
  VideoRunFiles files(o.out_dir, video_stem_);
  std::vector<std::string> overlay_paths;
  for (size_t k = 0; k < K; ++k) {
    files.view_dirs.push_back(viewFolder(k));
    overlay_paths.push_back((fs::path(viewFolder(k)) / (video_stem_ + "_overlay.mp4")).string());
  }
  Json views = Json::array();
  for (const std::string& v : o.views) views.push_back(v == "-" ? Json() : Json(v));
  FitRecord camera_of_rig;
  camera_of_rig.camera = views_[0].camera;
  camera_of_rig.camera_source = o.rig_path;
  VideoRun run(files,
               {{"video", video_path_},
                {"views", views},
                {"rig", o.rig_path},
                {"algorithm", algorithmName(o.params.algorithm)},
                {"fps", fps > 0 ? Json(fps) : Json()},
                {"camera", cameraJson(camera_of_rig)},
                {"run", videoRunIdentity()}},
               video_state_, video_path_);
  ViewOverlays overlays{std::vector<cv::VideoWriter>(K), std::vector<std::string>(K),
                        fps > 0 ? fps : 25};
  std::optional<InitialEstimate> previous = replayVideoFrames(run, caps, &overlays, counts);
  run.start(counts->json());
  ProgressLine progress("tracking the rig's videos", o.verbosity == 0);
  try {
    std::vector<cv::Mat> images;
    while (!o.max_frames || run.frames() < *o.max_frames) {
      throwIfInterrupted();
      if (!readVideoFrame(caps, run.frames(), &images)) break;
      trackVideoFrame(images, run, &previous, &overlays, fps, counts);
      progress.update(run.frames(), o.max_frames ? *o.max_frames : run.frames());
    }
  } catch (const Interrupted& signal) {
    run.stop(signalName(signal.signal), counts->json());
    overlays.finish(overlay_paths);
    throw;
  }
  progress.finish();
  overlays.finish(overlay_paths);
  if (run.frames() == 0) throw Error(video_path_, "holds no readable frame");
  run.finish(counts->json());
}

}  // namespace aam25d
