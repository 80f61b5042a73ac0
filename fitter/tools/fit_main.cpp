// aam25d-fit: fits a 2.5D AAM model file to images, folders of images and videos; writes the 2D
// landmarks, the metric 3D shape and the head pose of every image or frame.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "calib/calibration_io.h"
#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/created_folders.h"
#include "common/error.h"
#include "common/model_file.h"
#include "common/progress.h"
#include "common/record_file.h"
#include "common/text_case.h"
#include "datasets/image_folder.h"
#include "datasets/landmark_io.h"
#include "datasets/landmark_source.h"
#include "fitter/camera_rescale.h"
#include "fitter/fit_model.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"
#include "fitter/landmark_anchors.h"
#include "fitter/parameter_prior.h"
#include "fitter/tools/fit_output.h"
#include "fitter/tools/fit_start.h"
#include "fitter/tools/fit_summary.h"
#include "fitter/tools/rig_fit.h"
#include "fitter/tools/video_run.h"
#include "fitter/tracker.h"

namespace {

using namespace aam25d;
namespace fs = std::filesystem;
using Json = nlohmann::json;
using Clock = std::chrono::steady_clock;

const char* const kUsage = R"(usage:
  aam25d-fit --model MODEL [options] INPUT... -o OUT
  aam25d-fit --model MODEL --calib RIG --views DIR1 DIR2 [DIR3...] [options] -o OUT
inputs: image files, folders of images (.jpg .jpeg .png .bmp .tif .tiff .ppm .pgm; not their
  subfolders), video files (.mp4 .avi .mov .mkv .webm .m4v, or any other file OpenCV opens as a
  video), live streams (a URL OpenCV opens: rtsp://, http://, file://...; a v4l2 device file
  such as /dev/video0) and cameras (--input-device N). Images of another size than the camera (the model's, or --camera's) are fitted with
  the camera rescaled when the aspect ratio agrees within 1 % (with a warning), refused otherwise.
options:
  --model FILE          the model file (aam25d-build)
  -o DIR                output folder (created; outputs are written atomically)
  --camera FILE         fit through camera 1 of a calibration file (aam25d-calib, or any
                        OpenCV YAML with K1 or M1, D1 and image_size1 or image_size) instead of
                        the model's camera: the user's own calibrated camera
  --focal PX            fit through an uncalibrated pinhole of this focal length in pixels
                        (principal point at each image's centre, no distortion); the metric
                        depth and size then carry the focal length's error
  --algorithm NAME      {ALGORITHMS_25D} (default esfa); for a 2D AAM
                        (aam25d-build --2d): {ALGORITHMS_2D} (default sic2d)
  --robust-scale S      the robust algorithms' Talwar threshold: fraction:F (default fraction:0.1,
                        the largest F of the errors are outliers) or mad (per-pixel scales the
                        model stores)
  --max-iterations N    iteration limit per fit and level (default 40)
  --stall-iterations N  stop a level when N iterations in a row have not lowered its lowest
                        error (the fit returns the lowest-error iterate; default 8; 0: never)
  --levels all|finest   all (default): a model's coarse-to-fine levels, coarsest first (aam25d-
                        build --levels); finest: its finest level alone. Videos: frames started
                        from the previous frame always fit the finest level alone
  --prior W             the MAP fit's prior weight on the shape and appearance parameters
                        (default: the weight the model chose at build time; 0 = no priors, the
                        paper's maximum-likelihood fit)
  --pixel-noise N       the residual's noise model: per-sample (default: each sample weighed
                        by one over its residual variance in the model's training fits, so that
                        what varies from image to image, such as the background in the outline
                        band, aam25d-build --band, counts little; a 2D AAM has no such variances
                        and fits with one) or uniform (one variance for every sample, the paper's)
  --constraint-weight K  po2d3d, sic2d3d: K, the weight of the 2D+3D constraint that the 2D
                        shape project a 3D instance, against the image error's sum of squares
                        (default 10000, the paper's)
  --anchors SD|off      dlib starts: keep dlib's points as soft constraints through the fit,
                        each with this standard deviation as a share of dlib's outer-eye-corner
                        distance (dlib's own error on IMM: 0.03), weighed like the priors
                        (--prior 0 turns them off too). Default off: the image alone places the
                        landmarks (on IMM the anchors bring the shared points nearer but not the
                        whole face; docs/results/exp7-unseen.md)
  --tracking-prior W    videos: the prior weight of the frames started from the previous one
                        (default 0; frame 0 and re-detections use --prior)
  --tracking-shape-sigmas S|off  videos: a frame started from the previous one whose shape
                        ends implausibly far from the mean (its squared Mahalanobis distance
                        above the chi-square quantile of S normal sigmas) is fitted again from
                        the same start at --prior (default 8; off: never)
  --threads N           threads per fit (default 1; 0 = all cores)
  --init auto           (default) dlib where it can start the model, the face detector
                        (--detector) where it cannot or finds no face (then the Viola-Jones
                        cascade when --detector is dlib, whose search has just failed). Every
                        box found or nearly found (dlib's near misses) is a start, fitted
                        through the coarsest level; the fit leaving the least of the image
                        unexplained goes on (a near miss alone only where it explains the
                        image); so too the rig's views and the videos' re-detections
  --init detector       start from a face detection (--detector) and PnP; videos are tracked:
                        each frame starts from the previous one, re-detected when a fit fails
  --detector haar|dlib  the detector of the detector start and of the videos' re-detections:
                        haar (OpenCV's Viola-Jones cascade, the paper's) or dlib (dlib's HOG
                        detector), each placing the mean shape with the box relation the model
                        measured for it at build time (default {DEFAULT_DETECTOR})
  --init dlib           start from dlib's 68 points (HOG detector + shape predictor, Debian
                        libdlib-data) on the points the model's landmark scheme shares with
                        iBUG-68 (all of a 68-point model, 10 of IMM's 58; at least 6), by PnP;
                        videos: frame 0, then tracked as with detector
  --init landmarks      start from the landmark file beside each image (same stem, .pts .json
                        .dat or .asf) by PnP; for a video the file beside the video
                        (VIDEO_STEM.pts ...) starts frame 0, then the video is tracked
  --quiet               no progress lines and no per-video lines (warnings and the final
                        summary line stay)
  --verbose             also a line per image or video frame (status, iterations per level,
                        error, start, time)
  --version             the version and the file formats read and written
  -h, --help            this text
  --frames N            videos and streams: stop after N frames (a live stream runs until it ends
                        or is stopped otherwise)
  --input-device N      also track camera N (OpenCV's device index; outputs named deviceN)
  --resume              continue the partial runs of the videos in OUT (stopped by a signal, a
                        kill or a power cut) from their last finished frame, with the options,
                        model and video they were started with (refused when any differs); a
                        video already complete in OUT is left as it is. Images are fitted again
  --calib FILE          with --views: the calibrated rig whose synchronised views are fitted at
                        once (aam25d-calib's file; camera 1 the model's camera, checked)
  --views DIR|VIDEO...  one image folder (or one video) per rig camera, camera 1 first (2 or
                        more; the rig's first cameras); '-' for a camera of the rig left out
                        (--views L - R: cameras 1 and 3). Frames pair by the trailing number of
                        their file names, as aam25d-calib and aam25d-build pair them (frames in
                        one view only are named in a warning and skipped); videos by frame
                        index, tracked as one-view videos are (--frames applies). Every frame is one fit of the model to
                        all its views: one 3D shape and head pose in camera 1's frame, metric
                        (the rig fixes the size and depth one view cannot), the face's size
                        fitted too; each view's automatic start and own fit, their landmarks
                        triangulated, start it (--init landmarks: the views' landmark files).
                        The finest level is fitted; images are not rescaled
  --overlay             also draw each fit: the input with the projected mesh and landmarks, the
                        3D mesh from the front, the side and above, and the fit's numbers
outputs in OUT, per image IMAGE.ext:
  IMAGE.json            image, algorithm, status (converged, iteration_limit, diverged, no_face),
                        message, init, detection_box, starts_tried (the automatic starts the
                        fit chose from), iterations, level_iterations (per level,
                        coarsest first), error, cost (per iteration, the levels in turn),
                        landmarks, shape_camera_mm (v x 3, camera frame), pose {R, t_mm, yaw_deg,
                        pitch_deg, roll_deg}, p, lambda, time_ms, camera {K, distortion,
                        size, source: model, the --camera file or focal, ", rescaled" added
                        when rescaled to the image size}
  IMAGE.pts             the fitted landmarks (iBUG .pts, 1-based), whatever the status (see
                        the JSON); not written when no face was found
  IMAGE_overlay.png     with --overlay
per video or stream VIDEO.ext, written as the frames go (memory does not grow with them):
  VIDEO.frames.jsonl    while the video is tracked: one line per finished frame, the frame's
                        object as below (handed to the system per frame, on disk within a second)
  VIDEO.json            {"video", "algorithm", "fps", "run" (what --resume checks), "summary",
                        "frames": [one object per frame as IMAGE.json, plus frame,
                        frame_time_s, redetected, lost, shape_refit (fitted again with the
                        prior, --tracking-shape-sigmas); init is "tracked" for frames started
                        from the previous frame]}, assembled from VIDEO.frames.jsonl when the
                        video ends (the log is then removed). Until then it holds "partial"
                        {"reason": running, SIGINT, SIGTERM or SIGHUP, "frames": finished
                        frames, "frames_file"} and the summary so far instead of "frames"
  VIDEO_pts/VIDEO_000123.pts  the fitted landmarks of frame 123
  VIDEO_overlay.mp4     with --overlay (mp4v); a stopped run's holds its finished frames
per rig frame (--calib, --views), named after its first view's image IMAGE:
  IMAGE.json            as an image's, in camera 1's frame (landmarks: where the face projects
                        in camera 1), plus frame, rig, start (triangulated, or "view K's fit"),
                        starts_tried, size_ratio (the face's size against the model's mean), and
                        views [per camera: camera, image, status (fitted, no_image, no_face),
                        start, view_fit {status, iterations, error} (its own one-view fit),
                        landmarks, error, lambda]
  viewK/VIEWIMAGE.pts   view K's fitted landmarks; viewK/VIEWIMAGE_overlay.png with --overlay
per rig of videos, named after the first view's video VIDEO: VIDEO.json as a one-view video's
  (frames: the rig frame records above, plus redetected and lost; "views" the videos),
  streamed through VIDEO.frames.jsonl; viewK/VIDEO_000123.pts; viewK/VIDEO_overlay.mp4
A single image without a face is an error; in a folder or a video such images or frames are
recorded with status no_face. Exit status: 0 when at least one input was fitted, 1 on bad input
or when no face was found at all, 2 on a usage error. Ctrl-C (SIGINT, SIGTERM, SIGHUP) stops
after the current image or frame: finished images and frames stay, a video's run is marked
partial (continue it with --resume), and the exit status is that of the signal (130 for SIGINT).
)";

// kUsage with the algorithm names of the table (fitter/algorithms.h).
std::string usage() {
  std::string text = kUsage;
  auto put = [&](const std::string& key, const std::string& value) {
    text.replace(text.find(key), key.size(), value);
  };
  put("{ALGORITHMS_25D}", algorithmNames(AlgorithmFamily::kForwardsAdditive25d));
  put("{ALGORITHMS_2D}", algorithmNames(AlgorithmFamily::kInverseCompositional2d));
  put("{DEFAULT_DETECTOR}", kDefaultDetector);
  return text;
}

struct Options {
  std::string model_path, out_dir;
  std::vector<std::string> inputs;
  Params params;
  bool robust_scale_given = false;
  bool algorithm_given = false;
  InitKind init = InitKind::kAuto;
  std::string detector = kDefaultDetector;  // --detector
  int verbosity = 1;                        // 0 --quiet, 1 default, 2 --verbose
  std::string camera_path;                  // --camera
  std::optional<double> focal_px;           // --focal
  std::optional<double> tracked_prior_weight = TrackerParams{}.tracked_prior_weight;
  double implausible_shape_sigmas = TrackerParams{}.implausible_shape_sigmas;
  // dlib starts: the anchors' standard deviation as a share of dlib's outer-eye-corner
  // distance; 0 (default): no anchors.
  double anchor_sd = 0;
  bool overlay = false;
  std::optional<int> max_frames;  // --frames
  std::vector<int> devices;       // --input-device
  bool resume = false;
  std::string rig_path;            // --calib: fit the rig's views at once
  std::vector<std::string> views;  // --views
};

// --prior W, --tracking-prior W: a finite number >= 0.
double priorWeightOption(ArgList& args, const std::string& flag) {
  const double w = args.number(flag);
  if (!isValidPriorWeight(w))
    throw UsageError(flag + " must be a finite number >= 0 (0 = no priors)");
  return w;
}

RobustScale parseRobustScale(const std::string& text, double* fraction) {
  if (text == "mad") return RobustScale::kModelMad;
  if (text == "fraction") return RobustScale::kFraction;
  const std::string prefix = "fraction:";
  if (text.rfind(prefix, 0) == 0) {
    const std::string v = text.substr(prefix.size());
    try {
      size_t used = 0;
      const double f = std::stod(v, &used);
      if (used == v.size() && f >= 0 && f < 1) {
        *fraction = f;
        return RobustScale::kFraction;
      }
    } catch (const std::exception&) {
    }
    throw UsageError("--robust-scale fraction:F needs 0 <= F < 1, got '" + v + "'");
  }
  throw UsageError("--robust-scale expects mad or fraction:F, got '" + text + "'");
}

std::optional<Options> parseOptions(int argc, char** argv) {
  ArgList args(argc, argv);
  Options o;
  while (!args.empty()) {
    const std::string a = args.next();
    if (a == "-h" || a == "--help") {
      std::cout << usage();
      return std::nullopt;
    } else if (a == "--model") {
      o.model_path = args.value(a);
    } else if (a == "-o" || a == "--output") {
      o.out_dir = args.value(a);
    } else if (a == "--algorithm") {
      const std::string name = args.value(a);
      o.algorithm_given = true;
      try {
        o.params.algorithm = algorithmFromName(name);
      } catch (const Error&) {
        throw UsageError("unknown algorithm '" + name + "' (" +
                         algorithmNames(AlgorithmFamily::kForwardsAdditive25d) + ", " +
                         algorithmNames(AlgorithmFamily::kInverseCompositional2d) + ")");
      }
    } else if (a == "--robust-scale") {
      o.params.robust_scale = parseRobustScale(args.value(a), &o.params.outlier_fraction);
      o.robust_scale_given = true;
    } else if (a == "--max-iterations") {
      o.params.max_iterations = args.integer(a);
      if (o.params.max_iterations < 1 || o.params.max_iterations > 10000)
        throw UsageError("--max-iterations must be in 1..10000");
    } else if (a == "--stall-iterations") {
      o.params.stall_iterations = args.integer(a);
      if (o.params.stall_iterations < 0 || o.params.stall_iterations > 10000)
        throw UsageError("--stall-iterations must be in 0..10000 (0: never)");
    } else if (a == "--prior") {
      o.params.prior_weight = priorWeightOption(args, a);
    } else if (a == "--pixel-noise") {
      const std::string v = args.value(a);
      try {
        o.params.pixel_noise = pixelNoiseFromName(v);
      } catch (const Error& e) {
        throw UsageError(std::string("--pixel-noise: ") + e.what());
      }
    } else if (a == "--constraint-weight") {
      o.params.constraint_weight = args.number(a);
      if (!(o.params.constraint_weight > 0 && std::isfinite(o.params.constraint_weight)))
        throw UsageError("--constraint-weight must be a positive number");
    } else if (a == "--levels") {
      const std::string v = args.value(a);
      if (v != "all" && v != "finest")
        throw UsageError("--levels expects all or finest, got '" + v + "'");
      o.params.coarse_to_fine = v == "all";
    } else if (a == "--anchors") {
      const std::string v = args.value(a);
      if (v == "off") {
        o.anchor_sd = 0;
      } else {
        char* end = nullptr;
        o.anchor_sd = std::strtod(v.c_str(), &end);
        if (v.empty() || *end || !(o.anchor_sd > 0 && o.anchor_sd <= 1))
          throw UsageError("--anchors expects off or a share in (0, 1], got '" + v + "'");
      }
    } else if (a == "--tracking-prior") {
      o.tracked_prior_weight = priorWeightOption(args, a);
    } else if (a == "--tracking-shape-sigmas") {
      const std::string v = args.value(a);
      if (v == "off") {
        o.implausible_shape_sigmas = INFINITY;
      } else {
        char* end = nullptr;
        o.implausible_shape_sigmas = std::strtod(v.c_str(), &end);
        if (v.empty() || *end || !(o.implausible_shape_sigmas > 0) ||
            !std::isfinite(o.implausible_shape_sigmas))
          throw UsageError("--tracking-shape-sigmas expects off or a number > 0, got '" + v + "'");
      }
    } else if (a == "--threads") {
      o.params.threads = args.integer(a);
      if (o.params.threads < 0) throw UsageError("--threads must be >= 0 (0 = all cores)");
    } else if (a == "--init") {
      const std::string v = args.value(a);
      if (v == "auto")
        o.init = InitKind::kAuto;
      else if (v == "detector")
        o.init = InitKind::kDetector;
      else if (v == "landmarks")
        o.init = InitKind::kLandmarks;
      else if (v == "dlib")
        o.init = InitKind::kDlib;
      else
        throw UsageError("--init expects auto, detector, dlib or landmarks, got '" + v + "'");
    } else if (a == "--quiet") {
      o.verbosity = 0;
    } else if (a == "--verbose") {
      o.verbosity = 2;
    } else if (a == "--camera") {
      o.camera_path = args.value(a);
    } else if (a == "--focal") {
      const double f = args.number(a);
      if (!(f > 0) || !std::isfinite(f))
        throw UsageError("--focal must be a positive focal length in pixels");
      o.focal_px = f;
    } else if (a == "--detector") {
      o.detector = args.value(a);
      if (o.detector != "haar" && o.detector != "dlib")
        throw UsageError("--detector expects haar or dlib, got '" + o.detector + "'");
    } else if (a == "--overlay") {
      o.overlay = true;
    } else if (a == "--frames") {
      o.max_frames = args.integer(a);
      if (*o.max_frames < 1) throw UsageError("--frames must be at least 1");
    } else if (a == "--input-device") {
      const int device = args.integer(a);
      if (device < 0) throw UsageError("--input-device expects a device index >= 0");
      o.devices.push_back(device);
    } else if (a == "--resume") {
      o.resume = true;
    } else if (a == "--calib") {
      o.rig_path = args.value(a);
    } else if (a == "--views") {
      o.views = args.values(a, 0);
      if (o.views.size() < 2)
        throw UsageError(
            "--views needs a folder for each of at least two cameras of the rig, "
            "camera 1 first (got " +
            std::to_string(o.views.size()) + ")");
    } else if (a.rfind("--", 0) == 0 || (a.size() > 1 && a[0] == '-')) {
      throw UsageError("unknown option '" + a + "'");
    } else {
      o.inputs.push_back(a);
    }
  }
  if (o.model_path.empty()) throw UsageError("give the model file with --model");
  if (!o.camera_path.empty() && o.focal_px)
    throw UsageError("--camera and --focal both give the camera: give one");
  if (!o.rig_path.empty() || !o.views.empty()) {
    if (o.rig_path.empty()) throw UsageError("--views needs the rig's calibration (--calib)");
    if (o.views.empty())
      throw UsageError("--calib needs the views' folders (--views DIR1 DIR2 ...)");
    if (!o.inputs.empty() || !o.devices.empty())
      throw UsageError("with --calib the inputs are the --views folders; '" +
                       (o.inputs.empty() ? "--input-device" : o.inputs.front()) +
                       "' is not one of them");
    if (!o.camera_path.empty() || o.focal_px)
      throw UsageError("--calib gives every camera: --camera and --focal do not apply");
    if (o.resume)
      throw UsageError("--resume continues one-view videos; a rig's videos are fitted afresh");
  } else if (o.inputs.empty() && o.devices.empty()) {
    throw UsageError("give at least one image, folder, video, stream or --input-device");
  }
  if (o.out_dir.empty()) throw UsageError("give the output folder with -o");
  return o;
}

// ---------------------------------------------------------------------------------------------
// Inputs

struct Input {
  std::string path;  // a file, a stream URL, a device file, or "device:N" (--input-device)
  bool video = false;
  // A live source (a stream URL, a device): frames as they come, no frame count, no resume.
  bool stream = false;
  int device = -1;        // --input-device N
  std::string stem;       // output name stem
  Landmarks2D landmarks;  // --init landmarks: the start (read before anything is written)
};

// A URL OpenCV's video back ends open (rtsp://, http://, file://...).
bool isStreamUrl(const std::string& arg) { return arg.find("://") != std::string::npos; }

// A stream's output name: the URL's last path part without its extension ("stream" if none),
// in characters safe for a file name.
std::string streamStem(const std::string& url) {
  std::string last = url.substr(url.find("://") + 3);
  while (!last.empty() && last.back() == '/') last.pop_back();
  if (const size_t slash = last.rfind('/'); slash != std::string::npos)
    last = last.substr(slash + 1);
  last = last.substr(0, last.find_first_of("?#"));
  std::string stem = fs::path(last).stem().string();
  for (char& c : stem)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  return stem.empty() ? "stream" : stem;
}

std::string lowerExtension(const std::string& path) {
  return lowerCase(fs::path(path).extension().string());
}

bool isVideoExtension(const std::string& ext) {
  for (const char* e : {".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v"})
    if (ext == e) return true;
  return false;
}

bool isImageExtension(const std::string& ext) {
  for (const char* e : {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".ppm", ".pgm"})
    if (ext == e) return true;
  return false;
}

// Probing a file that is not a video makes OpenCV's video back ends complain on stderr; the
// tool says what is wrong itself.
class QuietVideoBackends {
 public:
  QuietVideoBackends()
      : previous_(cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT)) {}
  ~QuietVideoBackends() { cv::utils::logging::setLogLevel(previous_); }

 private:
  cv::utils::logging::LogLevel previous_;
};

// Opens a video input: a file, a stream URL, a device file or a device index. Streams and
// devices go to the back ends made for them (FFmpeg, then GStreamer, for URLs; V4L2 for
// cameras) rather than through every back end OpenCV has: probing the others (FireWire's
// enumerates the USB bus, and leaks doing so) finds nothing they would not.
bool openCapture(const Input& in, cv::VideoCapture* cap) {
  const QuietVideoBackends quiet;
  try {
    if (in.device >= 0) return cap->open(in.device, cv::CAP_V4L2);
    if (!in.stream) return cap->open(in.path);
    if (isStreamUrl(in.path))
      return cap->open(in.path, cv::CAP_FFMPEG) || cap->open(in.path, cv::CAP_GSTREAMER);
    return cap->open(in.path, cv::CAP_V4L2);  // a device file such as /dev/video0
  } catch (const cv::Exception&) {
    return false;
  }
}

bool opensAsVideo(const std::string& path) {
  const QuietVideoBackends quiet;
  cv::VideoCapture cap;
  try {
    if (!cap.open(path)) return false;
    cv::Mat frame;
    return cap.read(frame) && !frame.empty();
  } catch (const cv::Exception&) {
    return false;
  }
}

// Folders expand to their images; every file is classified (image or video) or refused.
std::vector<Input> expandInputs(const std::vector<std::string>& args,
                                const std::vector<int>& devices) {
  std::vector<Input> inputs;
  for (const std::string& a : args) {
    std::error_code ec;
    if (isStreamUrl(a)) {  // opened (and refused if it cannot be) when its turn comes
      Input in{a, true, true, -1, streamStem(a), {}};
      inputs.push_back(in);
      continue;
    }
    if (!fs::exists(a, ec)) throw Error(a, "no such file or folder");
    if (fs::is_character_file(a, ec)) {  // a v4l2 device such as /dev/video0
      inputs.push_back(Input{a, true, true, -1, fs::path(a).filename().string(), {}});
      continue;
    }
    if (fs::is_directory(a, ec)) {
      for (const std::string& image : listImages(a))
        inputs.push_back(Input{image, false, false, -1, fs::path(image).stem().string(), {}});
      continue;
    }
    const std::string ext = lowerExtension(a);
    bool video = false;
    if (isVideoExtension(ext)) {
      video = true;
    } else if (isImageExtension(ext)) {
      video = false;
    } else {
      bool image_reader = false;
      try {
        image_reader = cv::haveImageReader(a);
      } catch (const cv::Exception&) {
      }
      if (image_reader)
        video = false;
      else if (opensAsVideo(a))
        video = true;
      else
        throw Error(a, "neither an image nor a video OpenCV can open");
    }
    inputs.push_back(Input{a, video, false, -1, fs::path(a).stem().string(), {}});
  }
  for (const int d : devices)
    inputs.push_back(
        Input{"device:" + std::to_string(d), true, true, d, "device" + std::to_string(d), {}});
  return inputs;
}

// Two inputs with the same stem would write the same outputs; an output must never replace an
// input's own landmark file (OUT = the input folder).
void checkOutputNames(const std::vector<Input>& inputs, const std::string& out_dir) {
  std::map<std::string, std::string> owner;
  for (const Input& in : inputs) {
    const auto [it, fresh] = owner.emplace(in.stem, in.path);
    if (!fresh)
      throw Error(in.path, "its outputs would overwrite those of '" + it->second +
                               "' (same name stem '" + in.stem +
                               "'); fit them in separate runs or into separate -o folders");
    const std::optional<std::string> landmarks = findLandmarkFile(in.path);
    if (!landmarks) continue;
    for (const char* ext : {".pts", ".json"}) {
      const fs::path target = fs::path(out_dir) / (in.stem + ext);
      std::error_code ec;
      if (fs::exists(target, ec) && fs::equivalent(target, *landmarks, ec))
        throw Error(out_dir, "writing " + target.string() +
                                 " would replace the landmark file of '" + in.path +
                                 "'; choose another -o folder");
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Models per image size

// The camera the fits go through: the model's own (default), camera 1 of a calibration file
// (--camera) or a pinhole of a given focal length (--focal).
struct CameraChoice {
  enum class Kind { kModel, kFile, kFocal } kind = Kind::kModel;
  Camera file_camera;   // kFile
  std::string file;     // kFile
  double focal_px = 0;  // kFocal
};

// --focal F for width x height images: principal point at the image centre, no distortion.
Camera focalCamera(double focal_px, int width, int height) {
  Camera c;
  c.K << focal_px, 0, 0.5 * (width - 1), 0, focal_px, 0.5 * (height - 1), 0, 0, 1;
  c.D = Eigen::VectorXd::Zero(5);
  c.width = width;
  c.height = height;
  return c;
}

class FitterCache {
 public:
  FitterCache(const Model& model, const Params& params, const std::string& model_path,
              CameraChoice camera = {})
      : model_(model), params_(params), model_path_(model_path), camera_(std::move(camera)) {
    // The first size's fitter now, so that a model or camera that cannot be fitted fails before
    // any output.
    const bool file = camera_.kind == CameraChoice::Kind::kFile;
    const Camera& base = file ? camera_.file_camera : model.camera;
    entry(base.width, base.height, file ? camera_.file : model_path);
  }

  // The fitter for images of this size; the first image of a new size warns (rescaled camera)
  // or is refused (another aspect ratio). Its one-time precomputation is done here, so that the
  // first fit's time is the fit's.
  const Fitter& get(int width, int height, const std::string& input) {
    if (model_.is2d()) {  // a 2D AAM has no camera: one fitter for every image size
      width = model_.camera.width;
      height = model_.camera.height;
    }
    Entry& e = entry(width, height, input);
    if (!e.warm) e.fitter->precompute();
    e.warm = true;
    return *e.fitter;
  }
  // Where the camera of the fitter for this size (get() made it) comes from.
  struct CameraOrigin {
    std::string source;     // "model", the --camera file, "focal"; + ", rescaled"; "" for 2D
    bool rescaled = false;  // the model's or the file's camera rescaled to the image size
  };
  const CameraOrigin& cameraOrigin(int width, int height) const {
    static const CameraOrigin kNoCamera{"", false};  // a 2D AAM has none
    if (model_.is2d()) return kNoCamera;
    return fitters_.at({width, height}).camera_origin;
  }

 private:
  struct Entry {
    std::unique_ptr<Fitter> fitter;
    CameraOrigin camera_origin;
    bool warm = false;
  };

  // The camera for images of this size, and where it comes from.
  Camera cameraFor(int width, int height, const std::string& input, CameraOrigin* origin) const {
    if (camera_.kind == CameraChoice::Kind::kFocal) {
      origin->source = "focal";
      return focalCamera(camera_.focal_px, width, height);
    }
    const bool file = camera_.kind == CameraChoice::Kind::kFile;
    const Camera& base = file ? camera_.file_camera : model_.camera;
    const std::string& from = file ? camera_.file : model_path_;
    origin->source = file ? camera_.file : "model";
    if (width == base.width && height == base.height) return base;
    if (!sameAspectRatio(base, width, height))
      throw Error(input, "the image is " + sizeText(width, height) + " but the camera (" + from +
                             ") is " + sizeText(base.width, base.height) +
                             ", another aspect ratio: give this camera's calibration (--camera)");
    std::fprintf(stderr,
                 "aam25d-fit: warning: '%s' is %s but the camera (%s) is %s: fitting with the "
                 "camera rescaled by %.4g (same aspect ratio)\n",
                 input.c_str(), sizeText(width, height).c_str(), from.c_str(),
                 sizeText(base.width, base.height).c_str(),
                 static_cast<double>(width) / base.width);
    origin->source += ", rescaled";
    origin->rescaled = true;
    return rescaledCamera(base, width, height);
  }

  Entry& entry(int width, int height, const std::string& input) {
    auto it = fitters_.find({width, height});
    if (it != fitters_.end()) return it->second;
    CameraOrigin origin;
    Model model = model_;
    if (!model_.is2d()) {
      const Camera camera = cameraFor(width, height, input, &origin);
      try {
        model = withCamera(model_, camera);  // the model itself for its own camera
      } catch (const Error& e) {
        throw Error(camera_.kind == CameraChoice::Kind::kFile ? camera_.file : model_path_,
                    e.what());
      }
    }
    std::unique_ptr<Fitter> fitter;
    try {
      fitter = std::make_unique<Fitter>(std::move(model), params_);
    } catch (const Error& e) {
      throw Error(model_path_, e.what());
    }
    return fitters_.emplace(std::make_pair(width, height), Entry{std::move(fitter), origin, false})
        .first->second;
  }

  static std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }
  const Model& model_;
  Params params_;
  std::string model_path_;
  CameraChoice camera_;
  std::map<std::pair<int, int>, Entry> fitters_;
};

// --init landmarks: every input's landmark file, read up front so that a missing or wrong one
// stops the run before anything is written.
void readStartLandmarks(std::vector<Input>& inputs, int vertex_count) {
  for (Input& in : inputs) {
    const std::optional<std::string> file = findLandmarkFile(in.path);
    if (!file)
      throw Error(in.path, "--init landmarks: no landmark file beside it (" + in.stem +
                               ".pts, .json, .dat or .asf)");
    in.landmarks = readLandmarks(*file, vertex_count);
    in.landmarks.source = *file;
  }
}

InitialEstimate landmarkStart(const Model& model, const Input& in) {
  try {
    return initialEstimateFromLandmarks(model, in.landmarks.points);
  } catch (const Error& e) {
    throw Error(in.landmarks.source, e.what());
  }
}

double millisecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// ---------------------------------------------------------------------------------------------
// Images

struct Context {
  Options options;
  const Model* model = nullptr;
  std::unique_ptr<FitterCache> fitters;
  std::unique_ptr<AutomaticStarts> starts;  // not for --init landmarks on images alone
};

// The camera a record's fit went through.
void setCamera(const FitterCache& fitters, const Fitter& fitter, cv::Size size, FitRecord* r) {
  const FitterCache::CameraOrigin& origin = fitters.cameraOrigin(size.width, size.height);
  r->camera_source = origin.source;
  r->camera_rescaled = origin.rescaled;
  r->camera = fitter.model().camera;
}

FitRecord fitImage(Context& ctx, const Input& in, const cv::Mat& image, bool single) {
  FitRecord r;
  r.image = in.path;
  r.image_size = image.size();
  const Fitter& fitter = ctx.fitters->get(image.cols, image.rows, in.path);
  setCamera(*ctx.fitters, fitter, image.size(), &r);
  const Clock::time_point t0 = Clock::now();
  InitialEstimate start;
  if (ctx.options.init == InitKind::kLandmarks) {
    start = landmarkStart(fitter.model(), in);
    r.init = "landmarks";
  } else {
    std::optional<AutomaticStarts::Found> found = ctx.starts->fit(fitter, image);
    if (!found) {
      if (single) throw Error("no face detected in '" + in.path + "'");
      r.init = ctx.starts->lastInChain();
      r.fit.status = FitStatus::kNoFace;
      r.fit.algorithm = ctx.options.params.algorithm;
      r.fit.message = "no face detected";
      r.time_ms = millisecondsSince(t0);
      return r;
    }
    r.init = found->origin.init;
    r.detection = found->origin.detection;
    r.detector = found->origin.detector;
    r.starts_tried = found->starts_tried;
    r.fit = std::move(found->fit);
    r.time_ms = millisecondsSince(t0);
    return r;
  }
  r.fit = fitter.fit(image, start);
  r.time_ms = millisecondsSince(t0);
  return r;
}

void writeImageOutputs(Context& ctx, const Input& in, const cv::Mat& image, const FitRecord& r) {
  const fs::path out(ctx.options.out_dir);
  const std::string pts = (out / (in.stem + ".pts")).string();
  if (r.fit.status != FitStatus::kNoFace) {
    writePts(pts, fitLandmarks(*ctx.model, r.fit));
  } else {
    std::error_code ec;
    fs::remove(pts, ec);  // a stale fit of an earlier run would contradict the JSON
  }
  if (ctx.options.overlay)
    writeImageFile(
        (out / (in.stem + "_overlay.png")).string(),
        drawFitOverlay(image, ctx.fitters->get(image.cols, image.rows, in.path).model(), r));
  writeJsonFile((out / (in.stem + ".json")).string(), fitRecordJson(r));
}

void fitImages(Context& ctx, const std::vector<const Input*>& images, bool single,
               Summary* summary) {
  if (images.empty()) return;
  std::optional<ProgressLine> progress;
  if (images.size() > 1) progress.emplace("fitting", ctx.options.verbosity == 0);
  for (size_t i = 0; i < images.size(); ++i) {
    throwIfInterrupted();
    const Input& in = *images[i];
    const cv::Mat image = readImage(in.path);
    const FitRecord r = fitImage(ctx, in, image, single);
    writeImageOutputs(ctx, in, image, r);
    if (ctx.options.verbosity >= 2) printRecordLine(r);
    summary->add(r);
    ++summary->inputs;
    if (progress) progress->update(static_cast<int>(i + 1), static_cast<int>(images.size()));
  }
  if (progress) progress->finish();
}

// ---------------------------------------------------------------------------------------------
// Videos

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
  char checksum[16];
  std::snprintf(checksum, sizeof checksum, "%08x", recordFileChecksum(o.model_path));
  std::error_code ec;
  const Params& p = o.params;
  std::string robust = "mad";
  if (p.robust_scale == RobustScale::kFraction) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "fraction:%.17g", p.outlier_fraction);
    robust = buf;
  }
  std::string camera = "model";
  if (o.focal_px)
    camera = "focal " + Json(*o.focal_px).dump();
  else if (!o.camera_path.empty())
    camera = fs::weakly_canonical(o.camera_path, ec).string();
  return {
      {"model_checksum", checksum},
      {"model_bytes", fs::file_size(o.model_path, ec)},
      {"video", in.stream ? in.path : fs::weakly_canonical(in.path, ec).string()},
      {"video_frames", v.frame_count},
      {"image_size", {v.first.cols, v.first.rows}},
      {"algorithm", algorithmName(p.algorithm)},
      {"max_iterations", p.max_iterations},
      {"stall_iterations", p.stall_iterations},
      {"levels", p.coarse_to_fine ? "all" : "finest"},
      {"prior", p.prior_weight ? Json(*p.prior_weight) : Json("model")},
      {"pixel_noise", pixelNoiseName(p.pixel_noise)},
      {"tracking_prior", o.tracked_prior_weight ? Json(*o.tracked_prior_weight) : Json("prior")},
      {"tracking_shape_sigmas",
       std::isfinite(o.implausible_shape_sigmas) ? Json(o.implausible_shape_sigmas) : Json("off")},
      {"robust_scale", robust},
      {"init", initKindName(o.init)},
      {"detector", o.detector},
      {"camera", camera},
      {"anchors", o.anchor_sd},
      {"threads", p.threads},
      {"frames_limit", o.max_frames ? Json(*o.max_frames) : Json()}};
}

// --resume: where a video's run stands in OUT, and its VIDEO.json as read (without frames).
struct RunState {
  enum Kind { kFresh, kPartial, kComplete } kind = kFresh;
  Json stored;  // kPartial, kComplete
};

// Checked for every video before anything is written: a video without a run in OUT, a run of
// another model, video or options, or a live stream is refused.
RunState resumableState(const Options& o, const Input& in) {
  if (in.stream)
    throw Error(in.path,
                "--resume: a live stream or device cannot be resumed (its frames do not "
                "come again)");
  const VideoRunFiles files(o.out_dir, in.stem);
  std::error_code ec;
  if (!fs::exists(files.json, ec))
    throw Error(in.path, "--resume: '" + o.out_dir + "' holds no run of this video (no " +
                             fs::path(files.json).filename().string() +
                             "); run without --resume to start one");
  Json stored = readVideoJsonHeader(files.json);
  if (!stored.is_object() || !stored.contains("run"))
    throw Error(files.json, "--resume: not a video run of this version of aam25d-fit (no \"run\")");
  VideoSource v;
  openVideo(in, &v);
  if (const std::optional<std::string> m = runMismatch(stored["run"], runIdentity(o, in, v)))
    throw Error(files.json, "--resume: a run of another model, video or options; " + *m);
  if (!stored.contains("partial")) return {RunState::kComplete, std::move(stored)};
  const int frames = stored["partial"].value("frames", 0);
  if (frames > 0 && !fs::exists(files.log, ec))
    throw Error(files.log, "--resume: missing, but " + files.json + " says " +
                               std::to_string(frames) + " frames were finished");
  return {RunState::kPartial, std::move(stored)};
}

// Temporaries that a killed run left (an unfinished overlay, a landmark file being written).
void removeLeftTemporaries(const VideoRunFiles& files, const std::string& stem) {
  std::error_code ec;
  const fs::path out = fs::path(files.json).parent_path();
  for (const std::string& prefix : {"." + stem + "_overlay.tmp-", "." + stem + ".tmp-"})
    for (const auto& e : fs::directory_iterator(out.empty() ? "." : out, ec))
      if (e.path().filename().string().rfind(prefix, 0) == 0) fs::remove(e.path(), ec);
  for (const auto& e : fs::directory_iterator(files.pts_dir, ec))
    if (e.path().filename().string().rfind(".", 0) == 0) fs::remove(e.path(), ec);
}

void addVideoSummary(const Summary& summary, Summary* total) {
  total->fits += summary.fits;
  total->converged += summary.converged;
  total->iteration_limit += summary.iteration_limit;
  total->diverged += summary.diverged;
  total->no_face += summary.no_face;
  total->iterations += summary.iterations;
  total->time_ms += summary.time_ms;
  total->redetections += summary.redetections;
  total->shape_refits += summary.shape_refits;
  ++total->videos;
  ++total->inputs;
}

void fitVideo(Context& ctx, const Input& in, const RunState& run, Summary* total) {
  const RunState::Kind state = run.kind;
  const Options& o = ctx.options;
  const VideoRunFiles files(o.out_dir, in.stem);
  if (state == RunState::kComplete) {
    Summary done;
    done.addJson(run.stored.at("summary"));
    std::fprintf(stderr,
                 "aam25d-fit: warning: %s is complete in %s already (%d frames); --resume "
                 "leaves it as it is\n",
                 in.path.c_str(), o.out_dir.c_str(), done.records());
    addVideoSummary(done, total);
    return;
  }
  VideoSource v;
  openVideo(in, &v);
  const cv::Size size = v.first.size();
  const Fitter& fitter = ctx.fitters->get(size.width, size.height, in.path);
  FitRecord camera_of_video;
  setCamera(*ctx.fitters, fitter, size, &camera_of_video);
  const Model& model = fitter.model();
  TrackerParams tracker_params;
  tracker_params.tracked_prior_weight = o.tracked_prior_weight;
  tracker_params.implausible_shape_sigmas = o.implausible_shape_sigmas;
  Tracker tracker(fitter, *ctx.starts->detector(), tracker_params);
  Json header = {{"video", in.path},
                 {"algorithm", algorithmName(o.params.algorithm)},
                 {"fps", v.fps > 0 ? Json(v.fps) : Json()},
                 {"image_size", {size.width, size.height}},
                 {"camera_rescaled", camera_of_video.camera_rescaled},
                 {"camera", cameraJson(camera_of_video)},
                 {"run", runIdentity(o, in, v)}};

  removeLeftTemporaries(files, in.stem);
  std::error_code ec;
  if (state == RunState::kFresh) {
    std::optional<Json> earlier;
    if (fs::exists(files.json, ec)) try {
        earlier = readVideoJsonHeader(files.json);
      } catch (const Error&) {
      }
    if (earlier && earlier->contains("partial"))
      std::fprintf(stderr,
                   "aam25d-fit: warning: %s held a partial run of %s (%d frames); starting "
                   "over (--resume continues one)\n",
                   o.out_dir.c_str(), in.path.c_str(), (*earlier)["partial"].value("frames", 0));
    fs::remove(files.log, ec);
    fs::remove_all(files.pts_dir, ec);
  }
  fs::create_directories(files.pts_dir, ec);
  if (!fs::is_directory(files.pts_dir, ec)) throw Error(files.pts_dir, "cannot create the folder");

  Summary summary;
  int index = 0;  // the next frame
  std::optional<Interrupted> stopped;
  std::optional<FrameLog> log;
  auto writeRunState = [&](const std::string& reason) {
    Json j = header;
    j["partial"] = {{"reason", reason}, {"frames", index}, {"frames_file", files.log_name}};
    j["summary"] = summary.json();
    writeJsonFile(files.json, j);
  };
  auto track = [&](cv::VideoWriter* writer) {
    ProgressLine progress("tracking " + fs::path(in.path).filename().string(), o.verbosity == 0);
    cv::Mat frame = v.first;
    bool more = true;  // `frame` is frame `index`
    if (state == RunState::kPartial && fs::exists(files.log, ec)) {
      // The finished frames: counted, their overlays drawn again, the video read past them.
      std::optional<FitRecord> last;
      const FrameLogContents replayed = readFrameLog(files.log, [&](const Json& j) {
        if (!more)
          throw Error(in.path, "ends before frame " + std::to_string(index) +
                                   ", which its partial run's log holds");
        FitRecord r;
        try {
          r = fitRecordFromJson(j);
        } catch (const Error& e) {
          throw Error(files.log, "frame " + std::to_string(index) + ": " + e.what());
        }
        r.camera = camera_of_video.camera;
        r.camera_source = camera_of_video.camera_source;
        summary.add(r);
        if (r.redetected) ++summary.redetections;
        if (r.shape_refit) ++summary.shape_refits;
        if (writer) writer->write(drawFitOverlay(frame, model, r));
        ++index;
        more = writer ? v.cap.read(frame) && !frame.empty() : v.cap.grab();
        last = std::move(r);
      });
      if (more && !writer && index > 0) more = v.cap.retrieve(frame) && !frame.empty();
      if (last) tracker.restore(last->fit, last->lost);
      log.emplace(files.log, replayed.good_bytes);
      if (o.verbosity >= 1)
        std::printf("%s: resuming at frame %d%s\n", in.path.c_str(), index,
                    replayed.torn ? " (a torn last line of the log was dropped)" : "");
    } else {
      log.emplace(files.log, 0);
    }
    // Frame 0 from the landmarks or dlib, when given; re-detections by the detector.
    std::string seed_init;
    if (index == 0 && o.init == InitKind::kLandmarks) {
      tracker.seed(landmarkStart(model, in));
      seed_init = "landmarks";
    } else if (index == 0 && ctx.starts->dlib()) {
      if (const std::optional<InitialEstimate> s = ctx.starts->dlib()->start(model, frame)) {
        tracker.seed(*s);
        seed_init = "dlib";
      }
    }
    if (index == 0)
      header["init"] = seed_init.empty() ? "detector" : seed_init;
    else if (state == RunState::kPartial)
      header["init"] = run.stored.value("init", "");
    writeRunState("running");
    while (more && (!o.max_frames || index < *o.max_frames)) {
      try {
        throwIfInterrupted();
      } catch (const Interrupted& signal) {
        stopped = signal;
        break;
      }
      FitRecord r;
      r.image = in.path;
      r.frame = index;
      r.frame_time_s = v.fps > 0 ? index / v.fps : -1;
      r.image_size = size;
      r.camera_rescaled = camera_of_video.camera_rescaled;
      r.camera_source = camera_of_video.camera_source;
      r.camera = camera_of_video.camera;
      const Clock::time_point t0 = Clock::now();
      const TrackedFrame tf = tracker.track(frame);
      r.time_ms = millisecondsSince(t0);
      r.fit = tf.fit;
      r.fit.algorithm = o.params.algorithm;
      r.redetected = tf.redetected;
      r.lost = tf.lost;
      r.shape_refit = tf.refitted;
      r.detection = tf.detection;
      if (tf.detection) r.detector = ctx.starts->detector()->name();
      r.init =
          tf.redetected ? "detector" : (index == 0 && !seed_init.empty() ? seed_init : "tracked");
      summary.add(r);
      if (o.verbosity >= 2) printRecordLine(r);
      if (tf.redetected) ++summary.redetections;
      if (tf.refitted) ++summary.shape_refits;
      if (r.fit.status != FitStatus::kNoFace)
        writePts((fs::path(files.pts_dir) / (frameName(in.stem, index) + ".pts")).string(),
                 fitLandmarks(model, r.fit));
      log->append(fitRecordJson(r));
      if (writer) writer->write(drawFitOverlay(frame, model, r));
      ++index;
      progress.update(index, std::max(index, v.frame_count));
      more = v.cap.read(frame) && !frame.empty();
    }
    progress.finish();
    log->sync();
  };
  if (o.overlay) {
    const int P = (size.height + 1) / 2;
    const cv::Size overlay_size(size.width + size.width % 2 + 2 * P, 2 * P);
    writePathAtomically(files.overlay, [&](const std::string& tmp) {
      cv::VideoWriter writer(tmp, cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                             v.fps > 0 ? v.fps : 25, overlay_size);
      if (!writer.isOpened()) throw Error(files.overlay, "cannot open an mp4v video writer");
      track(&writer);
      writer.release();  // a stopped run's overlay too: its finished frames
    });
  } else {
    track(nullptr);
  }
  log.reset();
  if (stopped) {
    writeRunState(signalName(stopped->signal));
    std::fprintf(stderr,
                 "aam25d-fit: %s stopped by %s after %d frames; its outputs in %s are a partial "
                 "run: continue it with --resume\n",
                 in.path.c_str(), signalName(stopped->signal).c_str(), index, o.out_dir.c_str());
    throw *stopped;
  }
  writeFinishedVideoJson(files.json, header, summary.json(), files.log, index);
  fs::remove(files.log, ec);
  if (o.verbosity >= 1)
    std::printf(
        "%s: %d frames, %d converged, %d iteration limit, %d diverged, %d no face, %d "
        "re-detections, %d shape refits\n",
        in.path.c_str(), summary.records(), summary.converged, summary.iteration_limit,
        summary.diverged, summary.no_face, summary.redetections, summary.shape_refits);
  addVideoSummary(summary, total);
}

// ---------------------------------------------------------------------------------------------

// --calib RIG --views ...: the rig's frames, each fitted in all its views at once.
int fitRigViews(const Options& o, const Model& model) {
  RigFitOptions rig;
  rig.model_path = o.model_path;
  rig.rig_path = o.rig_path;
  rig.out_dir = o.out_dir;
  rig.views = o.views;
  rig.params = o.params;
  rig.init = o.init;
  rig.detector = o.detector;
  rig.anchor_sd = o.anchor_sd;
  rig.overlay = o.overlay;
  rig.verbosity = o.verbosity;
  rig.max_frames = o.max_frames;
  RigFit fit(rig, model);  // every check before anything is written
  CreatedFolders created(o.out_dir);
  prepareOutputFolder(o.out_dir);
  const Summary c = fit.run();
  std::printf(
      "aam25d-fit: %zu views, %d frame%s: %d converged, %d iteration limit, %d diverged, "
      "%d no face",
      o.views.size(), c.records(), c.records() == 1 ? "" : "s", c.converged, c.iteration_limit,
      c.diverged, c.no_face);
  if (c.fits)
    std::printf("; mean %.1f iterations, %.1f ms per frame", c.iterations / c.fits,
                c.time_ms / c.fits);
  if (c.redetections) std::printf("; %d re-detections", c.redetections);
  std::printf("\n");
  std::fflush(stdout);
  created.keep();
  if (c.fits == 0)
    throw Error("no face found in any frame of the views (" + std::to_string(c.records()) +
                " frames); outputs are in '" + o.out_dir + "'");
  return 0;
}

int run(int argc, char** argv) {
  deferInterrupts();  // stop between images and frames: finished ones stay, nothing half-written
  std::optional<Options> parsed = parseOptions(argc, argv);
  if (!parsed) return 0;
  Context ctx;
  ctx.options = *parsed;
  const Model model = loadModel(ctx.options.model_path);
  if (model.is2d() && !ctx.options.algorithm_given)
    ctx.options.params.algorithm = Algorithm::kSic2d;
  const Options& o = ctx.options;
  if (o.robust_scale_given && !isRobust(o.params.algorithm))
    std::fprintf(stderr,
                 "aam25d-fit: warning: --robust-scale only affects the robust algorithms "
                 "(%s), not %s\n",
                 algorithmNames([](const AlgorithmInfo& row) {
                   return row.weighting == Weighting::kRobust;
                 }).c_str(),
                 algorithmName(o.params.algorithm).c_str());

  ctx.model = &model;
  if (!o.rig_path.empty()) return fitRigViews(o, model);
  CameraChoice camera;
  if (!o.camera_path.empty() || o.focal_px) {
    if (model.is2d())
      throw UsageError(std::string(o.focal_px ? "--focal" : "--camera") +
                       ": a 2D AAM has no camera (it fits images of any size as they are)");
    if (o.focal_px) {
      camera.kind = CameraChoice::Kind::kFocal;
      camera.focal_px = *o.focal_px;
      std::fprintf(stderr,
                   "aam25d-fit: warning: --focal %g: an uncalibrated camera (principal point at "
                   "the image centre, no distortion); the metric depth and size carry the focal "
                   "length's error\n",
                   *o.focal_px);
    } else {
      camera.kind = CameraChoice::Kind::kFile;
      camera.file = o.camera_path;
      camera.file_camera = readCameraIntrinsics(o.camera_path, 1);
      if (camera.file_camera.width <= 0 || camera.file_camera.height <= 0)
        throw Error(o.camera_path, "has no image size for camera 1 (image_size1 or image_size)");
    }
  }
  ctx.fitters = std::make_unique<FitterCache>(model, o.params, o.model_path, camera);

  std::vector<Input> inputs = expandInputs(o.inputs, o.devices);
  checkOutputNames(inputs, o.out_dir);
  if (o.init == InitKind::kLandmarks) readStartLandmarks(inputs, model.vertexCount());
  std::vector<const Input*> images, videos;
  for (const Input& in : inputs) (in.video ? videos : images).push_back(&in);
  std::vector<RunState> video_states(videos.size());
  if (o.resume) {
    if (videos.empty()) throw UsageError("--resume continues videos, and no video was given");
    for (size_t i = 0; i < videos.size(); ++i) video_states[i] = resumableState(o, *videos[i]);
  }
  if (o.init != InitKind::kLandmarks || !videos.empty())
    ctx.starts =
        std::make_unique<AutomaticStarts>(model, o.init, o.detector, o.anchor_sd, !videos.empty());
  CreatedFolders created(o.out_dir);
  prepareOutputFolder(o.out_dir);

  // One image given as such: no face is an error. In a folder, a list or a video: a status.
  const bool single =
      inputs.size() == 1 && images.size() == 1 && !fs::is_directory(o.inputs.front());
  Summary summary;
  fitImages(ctx, images, single, &summary);
  for (size_t i = 0; i < videos.size(); ++i) fitVideo(ctx, *videos[i], video_states[i], &summary);

  std::printf(
      "aam25d-fit: %d input%s, %d %s: %d converged, %d iteration limit, %d diverged, %d no face",
      summary.inputs, summary.inputs == 1 ? "" : "s", summary.records(),
      summary.records() == 1 ? "image or frame" : "images or frames", summary.converged,
      summary.iteration_limit, summary.diverged, summary.no_face);
  if (summary.fits)
    std::printf("; mean %.1f iterations, %.1f ms per fit", summary.iterations / summary.fits,
                summary.time_ms / summary.fits);
  if (summary.videos) std::printf("; %d re-detections", summary.redetections);
  std::printf("\n");
  std::fflush(stdout);
  created.keep();
  if (summary.fits == 0)
    throw Error("no face found in any input (" + std::to_string(summary.records()) +
                " images or frames); outputs are in '" + o.out_dir + "'");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  aam25d::exitOnVersionFlag("aam25d-fit", argc, argv);
  return aam25d::runTool("aam25d-fit", usage().c_str(), [&] { return run(argc, argv); });
}
