#include "fitter/tools/fit_videos.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <string>

#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/error.h"
#include "common/progress.h"
#include "common/record_file.h"
#include "datasets/landmark_io.h"
#include "fitter/algorithms.h"
#include "fitter/tools/fit_output.h"
#include "fitter/tools/video_run.h"
#include "fitter/tracker.h"

namespace aam25d {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

// An opened video input and its first frame.
struct VideoSource {
  cv::VideoCapture cap;
  cv::Mat first;
  double fps = 0;
  int frame_count = -1;  // -1: unknown (a live stream)
};

void openVideo(const Input& in, VideoSource* v) {
  if (!openCapture(in, &v->cap) || !v->cap.isOpened())
    throw Error(in.path, in.stream ? "cannot open the stream or device" : "cannot open the video");
  if (!v->cap.read(v->first) || v->first.empty())
    throw Error(in.path, "the video holds no readable frame");
  v->fps = v->cap.get(cv::CAP_PROP_FPS);
  const double count = v->cap.get(cv::CAP_PROP_FRAME_COUNT);
  v->frame_count = in.stream || !(count > 0) ? -1 : static_cast<int>(count);
}

// What a video's results depend on: --resume continues a partial run only when all of it is
// the same (the model by its file's checksum, wherever it lies now).
Json runIdentity(const Options& o, const Input& in, const VideoSource& v) {
  std::error_code ec;
  std::string camera = "model";
  if (o.focal_px)
    camera = "focal " + Json(*o.focal_px).dump();
  else if (!o.camera_path.empty())
    camera = fs::weakly_canonical(o.camera_path, ec).string();
  Json identity = runIdentityOf(o.model_path, o.params, startOptionsOf(o, false), o.max_frames);
  identity["video"] = in.stream ? in.path : fs::weakly_canonical(in.path, ec).string();
  identity["video_frames"] = v.frame_count;
  identity["image_size"] = {v.first.cols, v.first.rows};
  identity["tracking_prior"] =
      o.tracked_prior_weight ? Json(*o.tracked_prior_weight) : Json("prior");
  identity["tracking_shape_sigmas"] =
      std::isfinite(o.implausible_shape_sigmas) ? Json(o.implausible_shape_sigmas) : Json("off");
  identity["tracking_tolerance_px"] = o.tracked_landmark_tolerance_px;
  identity["camera"] = camera;
  return identity;
}

void addVideoSummary(Summary summary, Summary* total) {
  summary.videos = 1;
  summary.inputs = 1;
  total->add(summary);
}

}  // namespace

RunState resumableState(const Options& o, const Input& in) {
  if (in.stream)
    throw Error(in.path,
                "--resume: a live stream or device cannot be resumed (its frames do not "
                "come again)");
  const VideoRunFiles files(o.out_dir, in.stem);
  std::error_code ec;
  // No run at all is refused before the video is opened, which could fail for its own reasons.
  if (!fs::exists(files.json, ec)) return storedRunState(files, in.path, o.out_dir, {});
  VideoSource v;
  openVideo(in, &v);
  return storedRunState(files, in.path, o.out_dir, runIdentity(o, in, v));
}

RunState continuableState(const Options& o, const Input& in) {
  std::error_code ec;
  if (in.stream || !fs::exists(VideoRunFiles(o.out_dir, in.stem).json, ec)) return {};
  try {
    return resumableState(o, in);
  } catch (const Error&) {
    return {};  // a run of other options, or one that cannot go on: a fresh run replaces it
  }
}

namespace {

// One video tracked into its run's files (VideoRun): the finished frames of a partial run
// replayed (counted, their overlays drawn again, the video read past them), then every further
// frame tracked from the one before, until the video ends, --frames, or a signal.
class OneViewVideo {
 public:
  OneViewVideo(FitContext& ctx, const Input& in, const RunState& state)
      : ctx_(ctx),
        o_(ctx.options),
        in_(in),
        state_(state),
        prepared_(openedVideo()),
        model_(prepared_.fitter->model()),
        tracker_(*prepared_.fitter, *ctx.starts->detector(), trackerParams()),
        run_(VideoRunFiles(o_.out_dir, in.stem), header(), state, in.path) {}

  void fit(cv::VideoWriter* writer) {
    ProgressLine progress("tracking " + fs::path(in_.path).filename().string(), o_.verbosity == 0);
    frame_ = v_.first;
    more_ = true;  // frame_ is frame frames()
    replayFinished(writer);
    seedFirstFrame();
    run_.start(summary_.json());
    while (more_ && (!o_.max_frames || run_.frames() < *o_.max_frames)) {
      try {
        throwIfInterrupted();
      } catch (const Interrupted& signal) {
        stopped_ = signal;
        break;
      }
      trackFrame(writer);
      progress.update(run_.frames(), std::max(run_.frames(), v_.frame_count));
      more_ = v_.cap.read(frame_) && !frame_.empty();
    }
    progress.finish();
  }

  // The run's end: partial (a signal: Interrupted thrown on) or finished.
  void end(Summary* total) {
    if (stopped_) {
      run_.stop(signalName(stopped_->signal), summary_.json());
      std::fprintf(stderr,
                   "aam25d-fit: %s stopped by %s after %d frames; its outputs in %s are a "
                   "partial run: continue it with --resume\n",
                   in_.path.c_str(), signalName(stopped_->signal).c_str(), run_.frames(),
                   o_.out_dir.c_str());
      throw *stopped_;
    }
    run_.finish(summary_.json());
    if (o_.verbosity >= 1)
      std::printf(
          "%s: %d frames, %d converged, %d iteration limit, %d diverged, %d no face, %d "
          "re-detections, %d shape refits\n",
          in_.path.c_str(), summary_.records(), summary_.converged, summary_.iteration_limit,
          summary_.diverged, summary_.no_face, summary_.redetections, summary_.shape_refits);
    addVideoSummary(summary_, total);
  }

  cv::Size size() const { return v_.first.size(); }
  double fps() const { return v_.fps; }
  const std::string& overlayPath() const { return run_.files().overlay; }

 private:
  FitterCache::Prepared openedVideo() {
    openVideo(in_, &v_);
    FitterCache::Prepared prepared = preparedFitter(ctx_, v_.first.size(), in_.path);
    setCamera(prepared, &camera_of_video_);
    return prepared;
  }

  TrackerParams trackerParams() const {
    TrackerParams p;
    p.tracked_prior_weight = o_.tracked_prior_weight;
    p.implausible_shape_sigmas = o_.implausible_shape_sigmas;
    p.tracked_landmark_tolerance_px = o_.tracked_landmark_tolerance_px;
    return p;
  }

  Json header() const {
    const cv::Size size = v_.first.size();
    return {{"video", in_.path},
            {"algorithm", algorithmName(o_.params.algorithm)},
            {"fps", v_.fps > 0 ? Json(v_.fps) : Json()},
            {"image_size", {size.width, size.height}},
            {"camera_rescaled", camera_of_video_.camera_rescaled},
            {"camera", cameraJson(camera_of_video_)},
            {"run", runIdentity(o_, in_, v_)}};
  }

  void count(const FitRecord& r) {
    summary_.add(r);
    if (r.redetected) ++summary_.redetections;
    if (r.shape_refit) ++summary_.shape_refits;
  }

  void replayFinished(cv::VideoWriter* writer) {
    std::optional<FitRecord> last;
    const std::optional<FrameLogContents> replayed = run_.replay(
        [&](const Json& j) {
          const int index = run_.frames();
          if (!more_)
            throw Error(in_.path, "ends before frame " + std::to_string(index) +
                                      ", which its partial run's log holds");
          FitRecord r;
          try {
            r = fitRecordFromJson(j);
          } catch (const Error& e) {
            throw Error(run_.files().log, "frame " + std::to_string(index) + ": " + e.what());
          }
          r.camera = camera_of_video_.camera;
          r.camera_source = camera_of_video_.camera_source;
          count(r);
          if (writer) writer->write(drawFitOverlay(frame_, model_, r));
          more_ = writer ? v_.cap.read(frame_) && !frame_.empty() : v_.cap.grab();
          last = std::move(r);
        },
        o_.verbosity >= 1);
    if (!replayed) return;
    if (more_ && !writer && run_.frames() > 0) more_ = v_.cap.retrieve(frame_) && !frame_.empty();
    if (last) tracker_.restore(last->fit, last->lost);
  }

  // Frame 0 from the landmarks or dlib, when given; re-detections by the detector.
  void seedFirstFrame() {
    if (run_.frames() == 0 && o_.init == InitKind::kLandmarks) {
      tracker_.seed(landmarkStart(model_, in_));
      seed_init_ = "landmarks";
    } else if (run_.frames() == 0) {
      if (const std::optional<InitialEstimate> s = ctx_.starts->dlibStart(model_, frame_)) {
        tracker_.seed(*s);
        seed_init_ = "dlib";
      }
    }
    if (run_.frames() == 0)
      run_.header()["init"] = seed_init_.empty() ? "detector" : seed_init_;
    else if (run_.resumed())
      run_.header()["init"] = state_.stored.value("init", "");
  }

  void trackFrame(cv::VideoWriter* writer) {
    const int index = run_.frames();
    FitRecord r;
    r.image = in_.path;
    r.frame = index;
    r.frame_time_s = v_.fps > 0 ? index / v_.fps : -1;
    r.image_size = v_.first.size();
    r.camera_rescaled = camera_of_video_.camera_rescaled;
    r.camera_source = camera_of_video_.camera_source;
    r.camera = camera_of_video_.camera;
    const Clock::time_point t0 = Clock::now();
    const TrackedFrame tf = tracker_.track(frame_);
    r.time_ms = millisecondsSince(t0);
    r.fit = tf.fit;
    r.fit.algorithm = o_.params.algorithm;
    r.redetected = tf.redetected;
    r.lost = tf.lost;
    r.shape_refit = tf.refitted;
    r.detection = tf.detection;
    if (tf.detection) r.detector = ctx_.starts->detector()->name();
    r.init =
        tf.redetected ? "detector" : (index == 0 && !seed_init_.empty() ? seed_init_ : "tracked");
    count(r);
    if (o_.verbosity >= 2) printRecordLine(r);
    if (r.fit.status != FitStatus::kNoFace)
      writePts((fs::path(run_.files().pts_dir) / (frameName(in_.stem, index) + ".pts")).string(),
               fitLandmarks(model_, r.fit));
    run_.append(fitRecordJson(r));
    if (writer) writer->write(drawFitOverlay(frame_, model_, r));
  }

  FitContext& ctx_;
  const Options& o_;
  const Input& in_;
  const RunState& state_;
  VideoSource v_;
  FitRecord camera_of_video_;
  FitterCache::Prepared prepared_;
  const Model& model_;
  Tracker tracker_;
  VideoRun run_;
  Summary summary_;
  std::string seed_init_;
  cv::Mat frame_;
  bool more_ = true;
  std::optional<Interrupted> stopped_;
};

}  // namespace

void fitVideo(FitContext& ctx, const Input& in, const RunState& run, Summary* total) {
  const Options& o = ctx.options;
  if (run.kind == RunState::kComplete) {
    Summary done;
    done.addJson(run.stored.at("summary"));
    warnRunComplete(in.path, o.out_dir, done.records());
    addVideoSummary(done, total);
    return;
  }
  OneViewVideo video(ctx, in, run);
  if (o.overlay) {
    const cv::Size size = video.size();
    const int P = (size.height + 1) / 2;
    const cv::Size overlay_size(size.width + size.width % 2 + 2 * P, 2 * P);
    writePathAtomically(video.overlayPath(), [&](const std::string& tmp) {
      cv::VideoWriter writer(tmp, cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                             video.fps() > 0 ? video.fps() : 25, overlay_size);
      if (!writer.isOpened()) throw Error(video.overlayPath(), "cannot open an mp4v video writer");
      video.fit(&writer);
      writer.release();  // a stopped run's overlay too: its finished frames
    });
  } else {
    video.fit(nullptr);
  }
  video.end(total);
}
}  // namespace aam25d
