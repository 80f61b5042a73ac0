// aam25d-fit: fits a 2.5D AAM model file to images, folders of images and videos; writes the 2D
// landmarks, the metric 3D shape and the head pose of every image or frame. The command line
// (fit_options), the inputs (fit_inputs), the images (fit_images), the videos (fit_videos) and
// a rig's views (rig_fit) each live in a file of their own; this one runs them.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "calib/calibration_io.h"
#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/created_folders.h"
#include "common/error.h"
#include "common/model_file.h"
#include "fitter/algorithms.h"
#include "fitter/automatic_start.h"
#include "fitter/fitter_cache.h"
#include "fitter/tools/fit_context.h"
#include "fitter/tools/fit_images.h"
#include "fitter/tools/fit_inputs.h"
#include "fitter/tools/fit_options.h"
#include "fitter/tools/fit_output.h"
#include "fitter/tools/fit_session.h"
#include "fitter/tools/fit_summary.h"
#include "fitter/tools/rig_fit.h"

namespace {

using namespace aam25d;
namespace fs = std::filesystem;

// --calib RIG --views ...: the rig's frames, each fitted in all its views at once.
int fitRigViews(const Options& o, const Model& model) {
  const RigFitOptions rig = rigFitOptionsOf(o);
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
  FitSession session(*parsed);
  const Options& o = session.options();
  if (!o.rig_path.empty()) return fitRigViews(o, session.model());

  std::vector<Input> inputs = expandInputs(o.inputs, o.devices);
  checkOutputNames(inputs, o.out_dir);
  if (o.init == InitKind::kLandmarks) readStartLandmarks(inputs, session.model().vertexCount());
  std::vector<const Input*> images, videos;
  for (const Input& in : inputs) (in.video ? videos : images).push_back(&in);
  std::vector<RunState> video_states(videos.size());
  if (o.resume) {
    if (videos.empty()) throw UsageError("--resume continues videos, and no video was given");
    for (size_t i = 0; i < videos.size(); ++i) video_states[i] = session.resumableState(*videos[i]);
  }
  CreatedFolders created(o.out_dir);
  prepareOutputFolder(o.out_dir);

  // One image given as such: no face is an error. In a folder, a list or a video: a status.
  const bool single =
      inputs.size() == 1 && images.size() == 1 && !fs::is_directory(o.inputs.front());
  Summary summary;
  session.fitImages(images, single, &summary);
  for (size_t i = 0; i < videos.size(); ++i)
    session.fitVideo(*videos[i], video_states[i], &summary);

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
