#pragma once
// aam25d-fit's command line: the usage text, the options and their parsing (every check that
// needs no file: a usage error is exit status 2, before anything is read or written).
#include <optional>
#include <string>
#include <vector>

#include "fitter/automatic_start.h"
#include "fitter/tracker.h"
#include "fitter/types.h"

namespace aam25d {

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
  double tracked_landmark_tolerance_px = TrackerParams{}.tracked_landmark_tolerance_px;
  // dlib starts: the anchors' standard deviation as a share of dlib's outer-eye-corner
  // distance; 0: no anchors; nullopt (default, --anchors model): the model's own.
  std::optional<double> anchor_sd;
  // dlib starts: dlib's points' noise as that share, under which the start fits the model's
  // shape to them (--start-shape); 0: the mean shape at their pose.
  double shape_sd = kDefaultStartShapeSd;
  // --contour-slide: the model's contour vertices slide to the silhouette (common/
  // contour_slide.h) where it holds curves; false: they stay fixed points.
  bool contour_slide = true;
  bool overlay = false;
  std::optional<int> max_frames;  // --frames
  std::vector<int> devices;       // --input-device
  bool resume = false;
  std::string rig_path;            // --calib: fit the rig's views at once
  std::vector<std::string> views;  // --views
};

// The usage text (with the algorithm names of fitter/algorithms.h and the default detector).
std::string usage();

// The automatic starts' options of a front end's (Options, RigFitOptions): one place that names
// every field, so a new one cannot be left out of a front end or of a video run's identity.
template <class FrontEndOptions>
StartOptions startOptionsOf(const FrontEndOptions& o, bool with_detector) {
  StartOptions s;
  s.init = o.init;
  s.detector = o.detector;
  s.anchor_sd = o.anchor_sd;
  s.shape_sd = o.shape_sd;
  s.with_detector = with_detector;
  return s;
}

// The options of argv, or nullopt after --help (the usage printed); throws UsageError.
std::optional<Options> parseOptions(int argc, char** argv);

// A fit session's options (fitter/tools/fit_session.h: aam25d-batch's workers, the Python
// module's FitSession): aam25d-fit's, without the program name and without inputs, which the
// session is given one by one. --model and -o are required; --input-device, --calib, --views
// and --resume are refused. Throws UsageError.
Options parseSessionOptions(const std::vector<std::string>& arguments);

}  // namespace aam25d
