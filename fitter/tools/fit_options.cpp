#include "fitter/tools/fit_options.h"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>

#include "common/cli.h"
#include "common/error.h"
#include "common/face_detector.h"
#include "fitter/algorithms.h"

namespace aam25d {

namespace {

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
                        depth and size then carry the focal length's error. Without --camera
                        or --focal, an image of another size than the model's camera is a
                        photograph of an unknown camera: fitted through the focal length its
                        EXIF data states, else the model's camera rescaled (same aspect
                        ratio), else a pinhole of a 60 degree field of view (the JSON's
                        camera.source says which)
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
  --anchors SD|off|model  dlib starts: keep dlib's points as soft constraints through the fit,
                        each with this standard deviation as a share of dlib's outer-eye-corner
                        distance (dlib's own error on IMM: 0.03), weighed like the priors
                        (--prior 0 turns them off too). Default model: the model's own, which
                        a model built with --photos holds (0.01: in the wild the anchors keep
                        dlib's shape where the appearance cannot; docs/results/exp9-wild.md)
                        and every other model does not (off: the image alone places the
                        landmarks; on IMM the anchors bring the shared points nearer but not
                        the whole face, docs/results/exp7-unseen.md)
  --start-shape SD|off  dlib starts: fit the model's shape and pose to dlib's points under the
                        shape prior, their noise SD as a share of dlib's outer-eye-corner
                        distance (default 0.03), so the fit begins where dlib ended; off: the
                        mean shape at the pose of dlib's points
  --contour-slide model|off  2.5D models: the jaw line's points slide across the cheeks to the
                        silhouette of the fitted pose, along the curves the model holds
                        (default model; format 1.11, aam25d-build --contour-slide on writes
                        them); off: they stay fixed points of the face, as in models without
                        curves
  --tracking-prior W    videos: the prior weight of the frames started from the previous one
                        (default 0; frame 0 and re-detections use --prior)
  --tracking-shape-sigmas S|off  videos: a frame started from the previous one whose shape
                        ends implausibly far from the mean (its squared Mahalanobis distance
                        above the chi-square quantile of S normal sigmas) is fitted again from
                        the same start at --prior (default 8; off: never)
  --tracking-tolerance PX|off  videos: a frame started from the previous one stops when an
                        update moves no landmark by more than PX pixels (default 0.1;
                        off: the stall window and --max-iterations alone)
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
                        video already complete in OUT is left as it is; a rig's videos (--calib)
                        likewise. Images are fitted again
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

}  // namespace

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

namespace {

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

// The fit's own parameters (--algorithm ... --threads); false when `a` is not one of them.
bool parseParamsOption(const std::string& a, ArgList& args, Options& o) {
  if (a == "--algorithm") {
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
  } else if (a == "--threads") {
    o.params.threads = args.integer(a);
    if (o.params.threads < 0) throw UsageError("--threads must be >= 0 (0 = all cores)");
  } else {
    return false;
  }
  return true;
}

// Option `name`'s value `v`: a share of dlib's outer-eye-corner distance in (0, 1], or off (0);
// `words` are the words the option takes besides a share, for the message.
double shareOrOff(const std::string& name, const std::string& v, const std::string& words) {
  if (v == "off") return 0;
  char* end = nullptr;
  const double share = std::strtod(v.c_str(), &end);
  if (v.empty() || *end || !(share > 0 && share <= 1))
    throw UsageError(name + " expects " + words + " or a share in (0, 1], got '" + v + "'");
  return share;
}

// How fits start and track (--init, --detector, --anchors, the camera, the tracking rules);
// false when `a` is not one of them.
bool parseStartOption(const std::string& a, ArgList& args, Options& o) {
  if (a == "--anchors") {
    const std::string v = args.value(a);
    if (v == "model")
      o.anchor_sd.reset();
    else
      o.anchor_sd = shareOrOff(a, v, "model, off");
  } else if (a == "--start-shape") {
    o.shape_sd = shareOrOff(a, args.value(a), "off");
  } else if (a == "--contour-slide") {
    const std::string v = args.value(a);
    if (v != "model" && v != "off") throw UsageError(a + " expects model or off, got '" + v + "'");
    o.contour_slide = v == "model";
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
  } else if (a == "--tracking-tolerance") {
    const std::string v = args.value(a);
    char* end = nullptr;
    o.tracked_landmark_tolerance_px = v == "off" ? 0 : std::strtod(v.c_str(), &end);
    if (v != "off" && (v.empty() || *end || !(o.tracked_landmark_tolerance_px > 0) ||
                       !std::isfinite(o.tracked_landmark_tolerance_px)))
      throw UsageError("--tracking-tolerance expects off or a number of pixels > 0, got '" + v +
                       "'");
  } else if (a == "--init") {
    const std::string v = args.value(a);
    const std::optional<InitKind> init = initKindFromName(v);
    if (!init)
      throw UsageError("--init expects auto, detector, dlib or landmarks, got '" + v + "'");
    o.init = *init;
  } else if (a == "--camera") {
    o.camera_path = args.value(a);
  } else if (a == "--focal") {
    const double f = args.number(a);
    if (!(f > 0) || !std::isfinite(f))
      throw UsageError("--focal must be a positive focal length in pixels");
    o.focal_px = f;
  } else if (a == "--detector") {
    o.detector = args.value(a);
    if (!isFaceDetectorName(o.detector))
      throw UsageError("--detector expects haar or dlib, got '" + o.detector + "'");
    if (!isFaceDetectorBuilt(o.detector))
      throw UsageError("--detector " + o.detector + ": this build has no " + o.detector +
                       " (AAM25D_WITH_DLIB=OFF)");
  } else {
    return false;
  }
  return true;
}

// A model, and --camera or --focal, not both: what every use of the options needs.
void checkModelAndCamera(const Options& o) {
  if (o.model_path.empty()) throw UsageError("give the model file with --model");
  if (!o.camera_path.empty() && o.focal_px)
    throw UsageError("--camera and --focal both give the camera: give one");
}

// What the options say together: one camera, a rig's views and nothing else, an output.
void checkOptions(const Options& o) {
  checkModelAndCamera(o);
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
  } else if (o.inputs.empty() && o.devices.empty()) {
    throw UsageError("give at least one image, folder, video, stream or --input-device");
  }
  if (o.out_dir.empty()) throw UsageError("give the output folder with -o");
}

// The options of `args`; nullopt after --help.
std::optional<Options> parseArgs(ArgList& args) {
  Options o;
  while (!args.empty()) {
    const std::string a = args.next();
    if (parseParamsOption(a, args, o) || parseStartOption(a, args, o)) continue;
    if (a == "-h" || a == "--help") {
      std::cout << usage();
      return std::nullopt;
    } else if (a == "--model") {
      o.model_path = args.value(a);
    } else if (a == "-o" || a == "--output") {
      o.out_dir = args.value(a);
    } else if (a == "--quiet") {
      o.verbosity = 0;
    } else if (a == "--verbose") {
      o.verbosity = 2;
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
  return o;
}

}  // namespace

std::optional<Options> parseOptions(int argc, char** argv) {
  ArgList args(argc, argv);
  std::optional<Options> o = parseArgs(args);
  if (o) checkOptions(*o);
  return o;
}

Options parseSessionOptions(const std::vector<std::string>& arguments) {
  std::vector<std::string> copies(1, "aam25d-fit");
  copies.insert(copies.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (std::string& a : copies) argv.push_back(a.data());
  ArgList args(static_cast<int>(argv.size()), argv.data());
  std::optional<Options> o = parseArgs(args);
  if (!o) throw UsageError("--help: a session's options print no usage (aam25d-fit --help does)");
  if (!o->inputs.empty())
    throw UsageError("a session's options hold no inputs ('" + o->inputs.front() +
                     "'): its fits are given them one by one");
  if (!o->devices.empty() || !o->rig_path.empty() || !o->views.empty() || o->resume)
    throw UsageError(
        "a session fits image and video files: --input-device, --calib, --views and --resume "
        "(a session continues a partial video itself) do not apply");
  checkModelAndCamera(*o);
  if (o->out_dir.empty()) throw UsageError("give the output folder with -o");
  return *o;
}

}  // namespace aam25d
