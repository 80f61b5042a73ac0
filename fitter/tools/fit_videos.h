#pragma once
// aam25d-fit's one-view videos: each tracked frame by frame (fitter/tracker.h) into the files of
// fitter/tools/video_run.h, stopped by a signal between frames and continued by --resume.
#include <nlohmann/json.hpp>

#include "fitter/tools/fit_context.h"
#include "fitter/tools/fit_inputs.h"
#include "fitter/tools/fit_summary.h"
#include "fitter/tools/video_run.h"

namespace aam25d {

// Checked for every video before anything is written: a video without a run in OUT, a run of
// another model, video or options, or a live stream is refused (an Error naming the file).
RunState resumableState(const Options& o, const Input& in);
// A batch's state of a video: fresh where OUT holds no run of it, or one that --resume would
// refuse (another model, video or options; its log lost); else the stored run's.
RunState continuableState(const Options& o, const Input& in);

// Tracks the video `in` from where `run` left it, adding its counts to `total`; a signal stops
// it between frames (Interrupted, the run marked partial).
void fitVideo(FitContext& ctx, const Input& in, const RunState& run, Summary* total);

}  // namespace aam25d
