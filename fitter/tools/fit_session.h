#pragma once
// One aam25d-fit run's state once its options are read: the model (read once), the prepared
// fitters per image size and the automatic starts, for input after input. aam25d-fit makes one
// per run; a worker of aam25d-batch (the Python module's FitSession) keeps one per batch and
// fits task after task with it, so the model is read and precomputed once per worker, and the
// outputs are aam25d-fit's files, written by the same code.
#include <memory>
#include <string>
#include <vector>

#include "common/model.h"
#include "fitter/tools/fit_context.h"
#include "fitter/tools/fit_inputs.h"
#include "fitter/tools/fit_options.h"
#include "fitter/tools/fit_summary.h"
#include "fitter/tools/video_run.h"

namespace aam25d {

class FitSession {
 public:
  // Reads the model (an Error naming it), applies --contour-slide off and a 2D AAM's default
  // algorithm, checks that the options can start the model (UsageError) and prepares the
  // camera's fitter. Warns of options that do not apply. `options.inputs` are not used.
  explicit FitSession(Options options);
  FitSession(const FitSession&) = delete;
  FitSession& operator=(const FitSession&) = delete;

  const Options& options() const { return ctx_.options; }
  const Model& model() const { return model_; }

  // aam25d-fit's images, in order, each one's outputs written to OUT as it finishes. `single`:
  // one image given as such, where no face is an Error (elsewhere it is a status).
  void fitImages(const std::vector<const Input*>& images, bool single, Summary* summary);
  // One video tracked from where `state` left it (fitter/tools/fit_videos.h).
  void fitVideo(const Input& video, const RunState& state, Summary* summary);
  // --resume's state of a video (an Error when there is no run of it in OUT, or one of other
  // options).
  RunState resumableState(const Input& video) const;
  // A batch's state of a video: fresh where OUT holds no run of it, or one of another model,
  // video or options (which a fit replaces, as aam25d-fit without --resume does); partial or
  // complete where it holds this run's.
  RunState continuableState(const Input& video) const;
  // A calibrated rig's synchronised views (aam25d-fit --calib RIG --views ...) fitted into
  // out_dir (created), the session's options otherwise, as aam25d-fit fits them. Image
  // folders are fitted afresh; videos continue the run out_dir holds where it is this one's
  // (a partial one goes on, a complete one is left as it is), else start afresh, as
  // continuableState's rules. Everything is checked before anything is written (RigFit).
  void fitRig(const std::string& rig_path, const std::vector<std::string>& views,
              const std::string& out_dir, Summary* summary);

 private:
  void makeStarts();

  Model model_;
  FitContext ctx_;
};

}  // namespace aam25d
