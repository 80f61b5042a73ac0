#pragma once
// aam25d-fit --calib RIG --views VIEW1 VIEW2 ...: one 2.5D model fitted to a calibrated rig's
// synchronised views at once (fitter/multiview_fitter.h), frame by frame: one 3D shape and head
// pose in camera 1's frame, in millimetres, per frame; the landmarks and the appearance's error
// per view.
#include <string>
#include <vector>

#include "common/model.h"
#include "common/rig.h"
#include "datasets/image_folder.h"
#include "fitter/multiview_fitter.h"
#include "fitter/tools/fit_start.h"
#include "fitter/types.h"

namespace aam25d {

struct RigFitOptions {
  std::string model_path, rig_path, out_dir;
  std::vector<std::string> views;  // one image folder per camera, camera 1 first
  Params params;
  InitKind init = InitKind::kAuto;
  std::string detector = kDefaultDetector;
  double anchor_sd = 0;
  bool overlay = false;
  int verbosity = 1;  // 0 quiet, 2 a line per frame
};

struct RigFitCounts {
  int frames = 0, converged = 0, iteration_limit = 0, diverged = 0, no_face = 0;
  double iterations = 0, time_ms = 0;
  int fits() const { return converged + iteration_limit + diverged; }
};

// The rig's camera 1 against the model's camera: "" when they agree within calibration noise
// (1 % in focal length and principal point), a warning's text when they differ by up to 5 %;
// throws Error naming the rig file when the image sizes differ or the intrinsics differ by more.
std::string checkRigCamera(const Camera& rig_camera1, const Camera& model_camera,
                           const std::string& rig_path, const std::string& model_path);

class RigFit {
 public:
  // Everything is checked before anything is written: the rig (readable, a camera per view,
  // camera 1 the model's), the views (image folders that share frames; frames in one view only
  // are named in warnings and skipped) and, for --init landmarks, every image's landmark file.
  // Throws Error naming the file, or UsageError.
  RigFit(const RigFitOptions& options, const Model& model);

  // Fits every frame into the output folder (which must exist): per frame FRAME.json (named
  // after the frame's first image), per view viewK/IMAGE.pts and, with overlays,
  // viewK/IMAGE_overlay.png. Stops between frames on a signal (throws Interrupted).
  RigFitCounts run();

 private:
  struct ViewStart;
  void fitFrame(const FrameGroup& group, size_t index, RigFitCounts* counts);

  RigFitOptions options_;
  const Model& model_;
  Rig rig_;
  std::vector<RigView> views_;
  std::unique_ptr<MultiViewFitter> fitter_;
  std::vector<std::unique_ptr<Fitter>> single_;  // per view, for the automatic starts
  std::unique_ptr<AutomaticStarts> starts_;
  std::vector<FrameGroup> frames_;
  std::vector<std::string> frame_stems_;                   // per frame: its JSON's name
  std::vector<std::vector<Landmarks2D>> start_landmarks_;  // --init landmarks: per frame, view
};

}  // namespace aam25d
