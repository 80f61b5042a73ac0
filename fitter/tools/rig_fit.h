#pragma once
// aam25d-fit --calib RIG --views VIEW1 VIEW2 ...: one 2.5D model fitted to a calibrated rig's
// synchronised views at once (fitter/multiview_fitter.h), frame by frame: one 3D shape and head
// pose in camera 1's frame, in millimetres, per frame; the landmarks and the appearance's error
// per view.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/landmarks.h"
#include "common/model.h"
#include "common/rig.h"
#include "datasets/image_folder.h"
#include "fitter/automatic_start.h"
#include "fitter/fitter.h"
#include "fitter/multiview_fitter.h"
#include "fitter/tools/fit_options.h"
#include "fitter/tools/fit_output.h"
#include "fitter/tools/fit_summary.h"
#include "fitter/tools/video_run.h"
#include "fitter/types.h"

namespace aam25d {

struct RigFitOptions {
  std::string model_path, rig_path, out_dir;
  // One image folder or video per camera, camera 1 first; "-" for a camera without a view.
  std::vector<std::string> views;
  std::optional<int> max_frames;  // videos: stop after this many frames
  Params params;
  InitKind init = InitKind::kAuto;
  std::string detector = kDefaultDetector;
  std::optional<double> anchor_sd;  // nullopt: the model's
  double shape_sd = kDefaultStartShapeSd;
  bool overlay = false;
  int verbosity = 1;    // 0 quiet, 2 a line per frame
  bool resume = false;  // videos: continue the partial run in out_dir (--resume)
};

// aam25d-fit's options as a rig fit's (its --calib, --views and -o included).
RigFitOptions rigFitOptionsOf(const Options& o);

// The rig's camera 1 against the model's camera: "" when they agree within calibration noise
// (1 % in focal length and principal point), a warning's text when they differ by up to 5 %;
// throws Error naming the rig file when the image sizes differ or the intrinsics differ by more.
std::string checkRigCamera(const Camera& rig_camera1, const Camera& model_camera,
                           const std::string& rig_path, const std::string& model_path);

class RigFit {
 public:
  // Everything is checked before anything is written: the rig (readable, a camera per view,
  // camera 1 the model's), the views (image folders that share frames, frames in one view only
  // named in warnings and skipped; or videos, readable, of the cameras' sizes) and, for --init
  // landmarks, every landmark file. Throws Error naming the file, or UsageError.
  RigFit(const RigFitOptions& options, const Model& model);

  // Fits every frame into the output folder (which must exist). Folders: per frame FRAME.json
  // (named after the frame's first image), per view viewK/IMAGE.pts and, with overlays,
  // viewK/IMAGE_overlay.png. Videos (tracked: each frame from the previous one, started afresh
  // in every view when that fit is lost): VIDEO.json (VIDEO: the first view's video) with every
  // frame's record, streamed through VIDEO.frames.jsonl as a one-view video's
  // (fitter/tools/video_run.h), viewK/VIDEO_000123.pts, viewK/VIDEO_overlay.mp4. Stops between
  // frames on a signal (throws Interrupted; a video's VIDEO.json then says "partial").
  Summary run();
  bool videos() const { return videos_; }  // the views are videos (else image folders)

 private:
  // One frame's fit: the multi-view result, where its start came from, and the per-view part
  // of its record so far (start, view_fit).
  struct FrameFit {
    MultiViewFitResult result;
    std::string init;
    nlohmann::json views;
    int tried = 0;
    bool fitted = false;  // false: no face in any view
  };
  void prepareFolders(const std::vector<std::string>& folders,
                      const std::vector<size_t>& camera_of);
  void prepareVideos(const std::vector<std::string>& videos);
  std::vector<Landmarks2D> landmarkFiles(const std::vector<std::string>& sources) const;
  std::vector<cv::Mat> readFrame(const FrameGroup& group) const;
  void checkSize(const cv::Mat& image, size_t k, const std::string& source) const;
  // From `previous` (a tracked frame), else from the landmark files, else automatically.
  FrameFit fitViews(const std::vector<cv::Mat>& images,
                    const std::vector<Landmarks2D>* landmark_files,
                    const std::optional<InitialEstimate>& previous) const;
  bool acceptable(const FrameFit& f) const;  // a video's next frame may start from it
  FitRecord recordOf(const FrameFit& f, const std::string& image) const;
  FitRecord viewRecord(const FitRecord& record, double view_error, size_t k) const;
  nlohmann::json frameJson(const FrameFit& f, const FitRecord& record, const std::string& key,
                           const std::vector<std::string>& sources,
                           const std::vector<cv::Mat>& images) const;
  std::string viewFolder(size_t k) const;
  void writeViewLandmarks(const FrameFit& f, const FitRecord& record, size_t k,
                          const std::string& pts) const;
  void count(const FitRecord& record, Summary* counts) const;
  void fitFrame(const FrameGroup& group, size_t index, Summary* counts);
  // Videos (fitter/tools/rig_videos.cpp).
  struct ViewOverlays;
  nlohmann::json videoRunIdentity() const;
  bool readVideoFrame(std::vector<cv::VideoCapture>& caps, int index,
                      std::vector<cv::Mat>* images) const;
  void drawVideoOverlays(const std::vector<cv::Mat>& images, const FitRecord& record,
                         const std::vector<double>& view_error, bool fitted,
                         ViewOverlays* overlays) const;
  std::optional<InitialEstimate> trackedStart(const FitRecord& record,
                                              const Eigen::VectorXd& lambda) const;
  std::optional<InitialEstimate> replayVideoFrames(VideoRun& run,
                                                   std::vector<cv::VideoCapture>& caps,
                                                   ViewOverlays* overlays, Summary* counts);
  void trackVideoFrame(const std::vector<cv::Mat>& images, VideoRun& run,
                       std::optional<InitialEstimate>* previous, ViewOverlays* overlays, double fps,
                       Summary* counts);
  void runVideos(Summary* counts);

  RigFitOptions options_;
  const Model& model_;
  Rig rig_;
  std::vector<RigView> views_;
  std::unique_ptr<MultiViewFitter> fitter_;
  std::vector<std::unique_ptr<Fitter>> single_;  // per view, for the automatic starts
  std::unique_ptr<AutomaticStarts> starts_;
  bool videos_ = false;
  std::vector<FrameGroup> frames_;                         // folders
  std::vector<std::string> frame_stems_;                   // folders: per frame, its JSON's name
  std::string video_path_, video_stem_;                    // videos: the first view's
  std::vector<std::vector<Landmarks2D>> start_landmarks_;  // --init landmarks: per frame, view
  double max_tracked_error_ = 0;                           // videos: the tracker's threshold
  nlohmann::json video_frames_ = nlohmann::json::array();  // videos: each view's frame count
  RunState video_state_;                                   // videos: fresh, or --resume's run
};

}  // namespace aam25d
