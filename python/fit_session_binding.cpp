// aam25d.FitSession over fitter/tools/fit_session.h: aam25d-fit's outputs, written by its own
// code, for inputs given one batch at a time. aam25d-batch's workers keep one per model and
// options, so each reads the model once. The fits run without the GIL (a Dask worker keeps
// answering its scheduler meanwhile).
#include "python/fit_session_binding.h"

#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

#include "common/cli.h"
#include "common/error.h"
#include "fitter/tools/fit_inputs.h"
#include "fitter/tools/fit_output.h"
#include "fitter/tools/fit_session.h"

namespace py = pybind11;

namespace aam25d::python {
namespace {

py::dict summaryDict(const Summary& s) {
  py::dict d;
  d["inputs"] = s.inputs;
  d["videos"] = s.videos;
  d["fits"] = s.fits;
  d["converged"] = s.converged;
  d["iteration_limit"] = s.iteration_limit;
  d["diverged"] = s.diverged;
  d["no_face"] = s.no_face;
  d["redetections"] = s.redetections;
  d["shape_refits"] = s.shape_refits;
  d["iterations"] = s.iterations;  // summed over the fits, as time_ms
  d["time_ms"] = s.time_ms;
  return d;
}

const char* stateName(RunState::Kind kind) {
  switch (kind) {
    case RunState::kFresh:
      return "fresh";
    case RunState::kPartial:
      return "partial";
    case RunState::kComplete:
      return "complete";
  }
  return "fresh";
}

// One video file: aam25d-fit's classification of it, refused when it is an image or a stream.
Input videoInput(const std::string& path) {
  std::vector<Input> inputs = expandInputs({path}, {});
  if (inputs.size() != 1 || !inputs.front().video || inputs.front().stream)
    throw Error(path, "is not a video file (FitSession.fit_images fits images)");
  return inputs.front();
}

}  // namespace

void bindFitSession(py::module_& m) {
  // aam25d-fit's usage errors (a wrong option): ValueError, as the module's other refusals.
  py::register_exception<UsageError>(m, "UsageError", PyExc_ValueError);
  m.def(
      "fit_inputs",
      [](const std::vector<std::string>& paths, const std::string& out_dir) {
        const std::vector<Input> inputs = expandInputs(paths, {});
        checkOutputNames(inputs, out_dir);
        py::list out;
        for (const Input& in : inputs) {
          if (in.stream)
            throw Error(in.path,
                        "is a live stream: it is fitted as it comes (aam25d-fit), not "
                        "as a batch task");
          py::dict d;
          d["path"] = in.path;
          d["video"] = in.video;
          d["stem"] = in.stem;
          out.append(d);
        }
        return out;
      },
      py::arg("paths"), py::arg("out_dir"),
      "aam25d-fit's inputs of these arguments: folders expanded to their images, each file an "
      "image or a video ({'path', 'video', 'stem'}), in aam25d-fit's order; aam25d.Error naming "
      "a file that is neither, and two inputs that would write the same outputs in out_dir.");
  m.def(
      "check_fit_options",
      [](const std::vector<std::string>& options) { parseSessionOptions(options); },
      py::arg("options"),
      "Checks FitSession's options without reading the model; aam25d.Error saying what is "
      "wrong.");
  py::class_<FitSession>(
      m, "FitSession",
      "aam25d-fit's run of one model and options, for inputs given batch by batch: the model "
      "is read once, every output is aam25d-fit's file, written by its code (atomically, as "
      "each image or frame finishes). options: aam25d-fit's arguments without the inputs, "
      "with --model and -o, e.g. ['--model', 'face.aam25d', '-o', 'out', '--overlay'].")
      .def(py::init([](const std::vector<std::string>& options) {
             return std::make_unique<FitSession>(parseSessionOptions(options));
           }),
           py::arg("options"))
      .def_property_readonly("out_dir", [](const FitSession& s) { return s.options().out_dir; })
      .def_property_readonly("model_path",
                             [](const FitSession& s) { return s.options().model_path; })
      .def(
          "fit_images",
          [](FitSession& s, const std::vector<std::string>& paths) {
            std::vector<Input> inputs = expandInputs(paths, {});
            for (const Input& in : inputs)
              if (in.video) throw Error(in.path, "is a video (FitSession.fit_video fits it)");
            checkOutputNames(inputs, s.options().out_dir);
            if (s.options().init == InitKind::kLandmarks)
              readStartLandmarks(inputs, s.model().vertexCount());
            Summary summary;
            {
              py::gil_scoped_release release;
              prepareOutputFolder(s.options().out_dir);
              std::vector<const Input*> images;
              for (const Input& in : inputs) images.push_back(&in);
              s.fitImages(images, /*single=*/false, &summary);
            }
            return summaryDict(summary);
          },
          py::arg("paths"),
          "Fits image files (or folders of them) in order, as aam25d-fit does; no face is a "
          "status. Returns the counts: inputs, fits, converged, iteration_limit, diverged, "
          "no_face, iterations and time_ms (sums).")
      .def(
          "video_state",
          [](const FitSession& s, const std::string& path) {
            return stateName(s.continuableState(videoInput(path)).kind);
          },
          py::arg("path"),
          "'fresh', 'partial' or 'complete': where OUT's run of this video stands for these "
          "options (a run of other options counts as fresh: a fit replaces it).")
      .def(
          "fit_video",
          [](FitSession& s, const std::string& path) {
            Input in = videoInput(path);
            if (s.options().init == InitKind::kLandmarks) {
              std::vector<Input> one{in};
              readStartLandmarks(one, s.model().vertexCount());
              in = one.front();
            }
            Summary summary;
            {
              py::gil_scoped_release release;
              prepareOutputFolder(s.options().out_dir);
              const RunState state = s.continuableState(in);
              if (state.kind == RunState::kComplete) {
                summary.addJson(state.stored.at("summary"));
                ++summary.videos;
                ++summary.inputs;
              } else {
                s.fitVideo(in, state, &summary);
              }
            }
            return summaryDict(summary);
          },
          py::arg("path"),
          "Tracks a video into OUT as aam25d-fit does: a partial run of these options (a "
          "process killed mid-video) continues where it stopped, by --resume's rules, so the "
          "frames are those of one uninterrupted run; a complete one is left as it is. "
          "Returns the counts, as fit_images.")
      .def(
          "fit_rig",
          [](FitSession& s, const std::string& rig, const std::vector<std::string>& views,
             const std::string& out_dir) {
            Summary summary;
            {
              py::gil_scoped_release release;
              s.fitRig(rig, views, out_dir, &summary);
            }
            return summaryDict(summary);
          },
          py::arg("rig"), py::arg("views"), py::arg("out_dir"),
          "Fits a calibrated rig's synchronised views (one image folder or video per camera, "
          "camera 1 first; '-' for a camera without one) into out_dir, as aam25d-fit --calib "
          "RIG --views ... -o out_dir does with this session's other options: folders afresh, "
          "videos continuing a partial run of these options. Returns the counts, as "
          "fit_images.");
}

}  // namespace aam25d::python
