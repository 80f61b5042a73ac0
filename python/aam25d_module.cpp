// The Python module `aam25d` over the fitting library: load a model, fit images (numpy arrays)
// from a face detection, landmarks or a pose, track a video's frames. Fits release the GIL, so
// a thread pool fits images in parallel on one Fitter; errors are aam25d.Error with the C++
// message. Documented by the docstrings here and the project README.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "common/error.h"
#include "common/image_file.h"
#include "common/model_file.h"
#include "common/model_summary.h"
#include "common/version.h"
#include "fitter/algorithms.h"
#include "fitter/automatic_start.h"
#include "fitter/camera_rescale.h"
#include "fitter/fitter.h"
#include "fitter/fitter_cache.h"
#include "fitter/initial_estimate.h"
#include "fitter/tracker.h"
#include "numpy_convert.h"
#include "python/build_binding.h"
#include "python/fit_session_binding.h"

namespace py = pybind11;

namespace aam25d::python {
namespace {

struct PyModel {
  std::shared_ptr<const Model> model;
  std::string path;
};

struct PyFitResult {
  FitResult fit;
  bool redetected = false;   // Tracker: the fit restarted from a new detection
  bool lost = false;         // Tracker: no usable fit in this frame
  bool shape_refit = false;  // Tracker: fitted again with the prior for an implausible shape
  std::optional<cv::Rect> detection;
  std::string init;  // what the fit started from: landmarks, pose, dlib, detector, tracked
};

struct PyFitter {
  std::shared_ptr<const Fitter> fitter;  // holds its own copy of the model
  // start=None: the library's automatic start, aam25d-fit's --init auto (thread-safe).
  std::unique_ptr<AutomaticStarts> starts;
  // Images of another size than the model camera's: aam25d-fit's camera of a photograph
  // (fitter/fitter_cache.h: rescaled, else the default field of view), made on first use.
  std::unique_ptr<FitterCache> other_sizes;
  std::mutex other_sizes_mutex;

  // The fitter of this image's camera; thread-safe (the cache under its lock).
  std::shared_ptr<const Fitter> fitterFor(const cv::Mat& image) {
    const Camera& own = fitter->model().camera;
    if (fitter->model().is2d() || (image.cols == own.width && image.rows == own.height))
      return fitter;
    const std::lock_guard<std::mutex> lock(other_sizes_mutex);
    if (!other_sizes)
      other_sizes = std::make_unique<FitterCache>(fitter->model(), fitter->params(), "the model");
    return other_sizes->get(image.cols, image.rows, "the image").fitter;
  }
};

Params makeParams(const Model& model, const std::optional<std::string>& algorithm,
                  int max_iterations, std::optional<double> prior, int threads,
                  const std::string& levels, const std::string& pixel_noise) {
  Params params;
  if (algorithm) {
    try {
      params.algorithm = algorithmFromName(*algorithm);
    } catch (const Error& e) {
      throw py::value_error(e.what());
    }
  } else {
    params.algorithm = model.is2d() ? Algorithm::kSic2d : Algorithm::kEsfa;
  }
  if (max_iterations < 1) throw py::value_error("max_iterations must be at least 1");
  params.max_iterations = max_iterations;
  if (prior && !isValidPriorWeight(*prior))
    throw py::value_error("prior must be a finite number >= 0 (0 = no priors)");
  params.prior_weight = prior;
  if (threads < 0) throw py::value_error("threads must be >= 0 (0 = all cores)");
  params.threads = threads;
  if (levels != "all" && levels != "finest")
    throw py::value_error("levels must be 'all' or 'finest', got '" + levels + "'");
  params.coarse_to_fine = levels == "all";
  try {
    params.pixel_noise = pixelNoiseFromName(pixel_noise);
  } catch (const Error& e) {
    throw py::value_error(e.what());
  }
  return params;
}

// init, detector: aam25d-fit's --init (auto, detector, dlib) and --detector.
StartOptions startOptions(const Model& model, const std::string& init,
                          const std::string& detector) {
  StartOptions o;
  const std::optional<InitKind> kind = initKindFromName(init);
  if (!kind || *kind == InitKind::kLandmarks)  // fit(image, start=landmarks) is that one
    throw py::value_error("init must be 'auto', 'detector' or 'dlib', got '" + init + "'");
  o.init = *kind;
  if (!isFaceDetectorName(detector) || !isFaceDetectorBuilt(detector))
    throw py::value_error("detector must be 'haar'" +
                          std::string(isFaceDetectorBuilt("dlib") ? " or 'dlib'" : "") + ", got '" +
                          detector + "'");
  o.detector = detector;
  if (const std::optional<std::string> problem = startProblem(model, o.init))
    throw py::value_error(*problem);
  return o;
}

// start: landmarks (v, 2), or a pose (R 3x3, t 3) of the mean shape.
InitialEstimate startFrom(const Fitter& fitter, const py::object& start) {
  const Model& model = fitter.model();
  if (py::isinstance<py::tuple>(start) || py::isinstance<py::list>(start)) {
    const py::sequence pose = start.cast<py::sequence>();
    if (pose.size() != 2)
      throw py::value_error("a pose start is (R, t): a 3x3 rotation and a 3-vector in mm");
    RigidTransform T;
    T.R = matrixFromArray(pose[0], 3, 3, "the start's R");
    T.t = matrixFromArray(pose[1], 3, 1, "the start's t");
    if (model.is2d()) throw py::value_error("a 2D AAM starts from landmarks or a detection");
    return InitialEstimate::fromPose(T);
  }
  const std::vector<Eigen::Vector2d> points = pointsFromArray(start, "the start landmarks");
  if (static_cast<int>(points.size()) != model.vertexCount())
    throw py::value_error("the start landmarks are " + std::to_string(points.size()) +
                          " points; the model has " + std::to_string(model.vertexCount()));
  return initialEstimateFromLandmarks(model, points);
}

PyFitResult fitImage(PyFitter& f, const py::object& image_object, const py::object& start) {
  const cv::Mat image = imageFromArray(image_object);
  PyFitResult r;
  if (!start.is_none()) {
    const bool pose = py::isinstance<py::tuple>(start) || py::isinstance<py::list>(start);
    std::shared_ptr<const Fitter> fitter;
    {
      py::gil_scoped_release release;
      fitter = f.fitterFor(image);
    }
    const InitialEstimate s = startFrom(*fitter, start);
    py::gil_scoped_release release;
    r.fit = fitter->fit(image, s);
    r.init = pose ? "pose" : "landmarks";
    return r;
  }
  py::gil_scoped_release release;
  const std::shared_ptr<const Fitter> fitter = f.fitterFor(image);
  std::optional<AutomaticStarts::Found> found = f.starts->fit(*fitter, image);
  if (!found) {
    r.fit.status = FitStatus::kNoFace;
    r.fit.algorithm = f.fitter->params().algorithm;
    r.fit.message = "no face detected";
    r.init = f.starts->lastInChain();
    return r;
  }
  r.detection = found->origin.detection;
  r.init = found->origin.init;
  r.fit = std::move(found->fit);
  return r;
}

struct PyTracker {
  py::object fitter_object;  // keeps the Fitter alive
  std::unique_ptr<FaceDetector> detector;
  std::unique_ptr<Tracker> tracker;
  int frames = 0;  // tracked so far: the first starts from dlib's points, as aam25d-fit's do
};

py::array_t<double> shapeView(const Eigen::VectorXd& s, int dims, py::handle base) {
  const py::ssize_t v = s.size() / dims;
  return readOnlyView(s.data(), {v, dims}, {1, v}, base);
}

py::array_t<double> matrixView(const Eigen::MatrixXd& m, py::handle base) {
  return readOnlyView(m.data(), {m.rows(), m.cols()}, {1, m.rows()}, base);
}

py::array_t<double> vectorView(const Eigen::VectorXd& v, py::handle base) {
  return readOnlyView(v.data(), {v.size()}, {1}, base);
}

// aam25d.Model: a model file's contents, read-only views.
void bindModel(py::module_& m) {
  py::class_<PyModel>(m, "Model", "A model file (aam25d-build); read-only.")
      .def_property_readonly("path", [](const PyModel& p) { return p.path; })
      .def_property_readonly("format_version",
                             [](const PyModel& p) { return p.model->format_version; })
      .def_property_readonly("is_2d", [](const PyModel& p) { return p.model->is2d(); })
      .def_property_readonly("landmark_scheme",
                             [](const PyModel& p) { return p.model->landmark_scheme; })
      .def_property_readonly("landmark_count",
                             [](const PyModel& p) { return p.model->landmark_count; })
      .def_property_readonly(
          "mean_shape",
          [](py::object self) {
            const Model& m = *self.cast<const PyModel&>().model;
            return m.is2d() ? shapeView(m.pdm2d.s0, 2, self) : shapeView(m.pdm.s0, 3, self);
          },
          "(v, 3) mm, or (v, 2) px for a 2D AAM")
      .def_property_readonly(
          "shape_modes",
          [](py::object self) {
            const Model& m = *self.cast<const PyModel&>().model;
            return matrixView(m.is2d() ? m.pdm2d.phi : m.pdm.phi, self);
          },
          "(3v, n): the PDM's modes over (X1..Xv, Y1..Yv, Z1..Zv)")
      .def_property_readonly("shape_variances",
                             [](py::object self) {
                               const Model& m = *self.cast<const PyModel&>().model;
                               return vectorView(m.is2d() ? m.pdm2d.variances : m.pdm.variances,
                                                 self);
                             })
      .def_property_readonly(
          "camera_matrix",
          [](const PyModel& p) { return toArray(Eigen::MatrixXd(p.model->camera.K)); })
      .def_property_readonly("distortion",
                             [](const PyModel& p) { return toArray(p.model->camera.D); })
      .def_property_readonly("image_size",
                             [](const PyModel& p) {
                               return py::make_tuple(p.model->camera.width, p.model->camera.height);
                             })
      .def_property_readonly("base_pose",
                             [](const PyModel& p) {
                               return py::make_tuple(
                                   toArray(Eigen::MatrixXd(p.model->base_pose.R)),
                                   toArray(Eigen::VectorXd(p.model->base_pose.t)));
                             })
      .def_property_readonly("appearance_mean",
                             [](py::object self) {
                               return vectorView(self.cast<const PyModel&>().model->appearance.mean,
                                                 self);
                             })
      .def_property_readonly("appearance_modes",
                             [](py::object self) {
                               return matrixView(
                                   self.cast<const PyModel&>().model->appearance.modes, self);
                             })
      .def_property_readonly(
          "levels",
          [](const PyModel& p) { return 1 + static_cast<int>(p.model->coarse_levels.size()); })
      .def_property_readonly("prior_weight", [](const PyModel& p) { return p.model->prior_weight; })
      .def(
          "with_camera",
          [](const PyModel& p, const py::object& K, const py::object& distortion,
             std::pair<int, int> image_size) {
            Camera c;
            c.K = matrixFromArray(K, 3, 3, "K");
            const py::array d = py::array::ensure(distortion);
            if (!d || d.ndim() != 1)
              throw py::value_error("distortion must be a 1-D array (0, 4, 5 or 8 coefficients)");
            c.D = matrixFromArray(d, static_cast<int>(d.shape(0)), 1, "distortion");
            c.width = image_size.first;
            c.height = image_size.second;
            PyModel out;
            out.model = std::make_shared<const Model>(withCamera(*p.model, c));
            out.path = p.path;
            return out;
          },
          py::arg("K"), py::arg("distortion"), py::arg("image_size"),
          "The model through another calibrated camera (K 3x3, OpenCV distortion, (width, "
          "height)): aam25d-fit --camera.")
      .def(
          "with_focal",
          [](const PyModel& p, double focal_px, std::pair<int, int> image_size) {
            if (p.model->is2d())
              throw py::value_error("a 2D AAM has no camera (it fits images of any size)");
            if (!(focal_px > 0) || !std::isfinite(focal_px))
              throw py::value_error("focal_px must be a positive focal length in pixels");
            if (image_size.first <= 0 || image_size.second <= 0)
              throw py::value_error("image_size must be positive (width, height)");
            PyModel out;
            out.model = std::make_shared<const Model>(
                withCamera(*p.model, focalCamera(focal_px, image_size.first, image_size.second)));
            out.path = p.path;
            return out;
          },
          py::arg("focal_px"), py::arg("image_size"),
          "The model through an uncalibrated pinhole of this focal length for images of "
          "image_size (width, height): principal point at the image centre, no distortion, as "
          "aam25d-fit --focal. The metric depth and size then carry the focal length's error.")
      .def(
          "inspect",
          [](const PyModel& p) {
            return py::module_::import("json").attr("loads")(modelSummaryJson(*p.model).dump());
          },
          "The model's summary as a dict: the fields of aam25d-inspect --json.")
      .def("__repr__", [](const PyModel& p) {
        return "<aam25d.Model '" + p.path + "': " + std::to_string(p.model->landmark_count) +
               " landmarks (" + p.model->landmark_scheme + "), format " + p.model->format_version +
               ">";
      });
}

// aam25d.load_model and aam25d.read_image.
void bindFiles(py::module_& m) {
  m.def(
      "load_model",
      [](const std::string& path) {
        PyModel p;
        p.model = std::make_shared<const Model>(loadModel(path));
        p.path = path;
        return p;
      },
      py::arg("path"), "Reads a model file; aam25d.Error naming the file when it cannot.");

  m.def(
      "read_image", [](const std::string& path) { return arrayFromBgrImage(readImageFile(path)); },
      py::arg("path"),
      "An image file as aam25d-fit reads it: uint8 HxWx3, BGR (OpenCV's decoder, so the "
      "pixels, and the fits, are the command line's); aam25d.Error naming the file when it "
      "cannot be read.");
}

// aam25d.FitResult: one fit as numpy arrays and numbers.
void bindFitResult(py::module_& m) {
  py::class_<PyFitResult>(m, "FitResult", "One fit: numpy arrays and numbers.")
      .def_property_readonly("status",
                             [](const PyFitResult& r) { return fitStatusName(r.fit.status); })
      .def_property_readonly("message", [](const PyFitResult& r) { return r.fit.message; })
      .def_property_readonly("algorithm",
                             [](const PyFitResult& r) { return algorithmName(r.fit.algorithm); })
      .def_property_readonly("landmarks",
                             [](const PyFitResult& r) { return toArray(r.fit.landmarks); })
      .def_property_readonly("shape_camera_mm",
                             [](const PyFitResult& r) {
                               return toArray(Eigen::MatrixXd(r.fit.shape_camera.transpose()));
                             })
      .def_property_readonly("R",
                             [](const PyFitResult& r) {
                               return toArray(Eigen::MatrixXd(r.fit.head_pose.pdm_to_camera.R));
                             })
      .def_property_readonly("t",
                             [](const PyFitResult& r) {
                               return toArray(Eigen::VectorXd(r.fit.head_pose.pdm_to_camera.t));
                             })
      .def_property_readonly(
          "pose",
          [](const PyFitResult& r) {
            return py::make_tuple(toArray(Eigen::MatrixXd(r.fit.head_pose.pdm_to_camera.R)),
                                  toArray(Eigen::VectorXd(r.fit.head_pose.pdm_to_camera.t)));
          },
          "(R, t): the PDM frame in the camera frame, t in mm; a pose start for the next fit")
      .def_property_readonly("yaw", [](const PyFitResult& r) { return r.fit.head_pose.yaw; })
      .def_property_readonly("pitch", [](const PyFitResult& r) { return r.fit.head_pose.pitch; })
      .def_property_readonly("roll", [](const PyFitResult& r) { return r.fit.head_pose.roll; })
      .def_property_readonly("p", [](const PyFitResult& r) { return toArray(r.fit.p); })
      .def_property_readonly("lam", [](const PyFitResult& r) { return toArray(r.fit.lambda); })
      .def_property_readonly(
          "p3d", [](const PyFitResult& r) { return toArray(r.fit.p3d); },
          "2D+3D AAMs (po2d3d, sic2d3d): the 3D shape's parameters (Model::shape3d); empty "
          "otherwise")
      .def_property_readonly(
          "weak_perspective_scale",
          [](const PyFitResult& r) { return r.fit.weak_perspective_scale; },
          "2D+3D AAMs: the weak-perspective camera's scale (image pixels per unit of the 3D "
          "shape); 0 otherwise")
      .def_property_readonly(
          "similarity",
          [](const PyFitResult& r) { return toArray(Eigen::VectorXd(r.fit.similarity)); },
          "2D models: the similarity's parameters q of N(x; q) (Matthews and Baker); zeros for "
          "2.5D models")
      .def_property_readonly(
          "visible_fraction", [](const PyFitResult& r) { return r.fit.visible_fraction; },
          "robust algorithms: the share of samples with a non-zero weight (1 otherwise)")
      .def_property_readonly("error", [](const PyFitResult& r) { return r.fit.error; })
      .def_property_readonly("iterations", [](const PyFitResult& r) { return r.fit.iterations; })
      .def_property_readonly("level_iterations",
                             [](const PyFitResult& r) { return r.fit.level_iterations; })
      .def_property_readonly("cost", [](const PyFitResult& r) { return r.fit.cost; })
      .def_property_readonly("redetected", [](const PyFitResult& r) { return r.redetected; })
      .def_property_readonly("lost", [](const PyFitResult& r) { return r.lost; })
      .def_property_readonly(
          "init", [](const PyFitResult& r) { return r.init; },
          "what the fit started from: 'landmarks', 'pose', 'dlib', 'detector' (aam25d-fit's "
          "\"init\"), or 'tracked' (a Tracker's frame from the previous one)")
      .def_property_readonly("shape_refit", [](const PyFitResult& r) { return r.shape_refit; })
      .def_property_readonly("detection_box",
                             [](const PyFitResult& r) -> py::object {
                               if (!r.detection) return py::none();
                               return py::make_tuple(r.detection->x, r.detection->y,
                                                     r.detection->width, r.detection->height);
                             })
      .def("__repr__", [](const PyFitResult& r) {
        return "<aam25d.FitResult " + fitStatusName(r.fit.status) + ", " +
               std::to_string(r.fit.iterations) + " iterations, error " +
               std::to_string(r.fit.error) + ">";
      });
}

// aam25d.Fitter: fits of one model, with the library's automatic start.
void bindFitter(py::module_& m) {
  py::class_<PyFitter>(m, "Fitter",
                       "A fitter of one model; read-only after construction, so one Fitter can "
                       "serve fits on several threads (the GIL is released while fitting).")
      .def(py::init([](const PyModel& model, std::optional<std::string> algorithm,
                       int max_iterations, std::optional<double> prior, int threads,
                       const std::string& levels, const std::string& pixel_noise,
                       const std::string& init, const std::string& detector,
                       const std::string& contour_slide) {
             if (contour_slide != "model" && contour_slide != "off")
               throw py::value_error("contour_slide must be 'model' or 'off', got '" +
                                     contour_slide + "'");
             // 'off': the contour vertices fixed, as aam25d-fit --contour-slide off.
             const Model* used = model.model.get();
             Model fixed_contour;
             if (contour_slide == "off" && !used->contour_curves.empty()) {
               fixed_contour = *used;
               fixed_contour.contour_curves.clear();
               used = &fixed_contour;
             }
             auto f = std::make_unique<PyFitter>();
             const Params params =
                 makeParams(*used, algorithm, max_iterations, prior, threads, levels, pixel_noise);
             auto fitter = std::make_shared<Fitter>(*used, params);
             fitter->precompute();
             f->fitter = std::move(fitter);
             f->starts =
                 std::make_unique<AutomaticStarts>(*used, startOptions(*used, init, detector));
             return f;
           }),
           py::arg("model"), py::arg("algorithm") = py::none(), py::arg("max_iterations") = 40,
           py::arg("prior") = py::none(), py::arg("threads") = 1, py::arg("levels") = "all",
           py::arg("pixel_noise") = "per-sample", py::arg("init") = "auto",
           py::arg("detector") = kDefaultDetector, py::arg("contour_slide") = "model",
           "algorithm: esfa (default; sic2d for a 2D AAM), sfa, nfa, enfa, the robust ones, ...; "
           "prior: the MAP weight (default: the model's, 0 = maximum likelihood); levels: 'all' "
           "(coarse to fine) or 'finest'; pixel_noise: 'per-sample' (default: each sample "
           "weighed by its training residual variance) or 'uniform' (the paper's); init: how "
           "fit(image) starts without a start, as aam25d-fit --init: 'auto' (default: dlib's "
           "points where dlib can start the model, then the detector's boxes), 'detector' or "
           "'dlib'; detector: 'dlib' (default where built in) or 'haar', as --detector; "
           "contour_slide: 'model' (default: the jaw slides where the model holds contour "
           "curves, aam25d-build --contour-slide on) or 'off', as --contour-slide.")
      .def("fit", &fitImage, py::arg("image"), py::arg("start") = py::none(),
           "Fits a numpy image (uint8 HxW / HxWx3 BGR / HxWx4, or float32 HxW). An image of "
           "another size than the model camera's is a photograph of an unknown camera, fitted "
           "as aam25d-fit fits it: the model's camera rescaled (same aspect ratio), else a "
           "pinhole of a 60 degree field of view (a numpy image has no EXIF data). start: None "
           "(aam25d-fit's --init auto: dlib's points where dlib can "
           "start "
           "the model, then every box the face detector (dlib's HOG detector where built in, else "
           "the Viola-Jones cascade) found or nearly found; the fit the model explains best is "
           "kept), landmarks (v, 2), or a pose (R, t) of the mean "
           "shape. A failed fit is a status ('diverged', 'no_face'), not an exception.")
      .def_property_readonly("algorithm", [](const PyFitter& f) {
        return algorithmName(f.fitter->params().algorithm);
      });
}

// aam25d.Tracker: a video's fits, aam25d-fit's tracking rules.
void bindTracker(py::module_& m) {
  py::class_<PyTracker>(m, "Tracker",
                        "A video's fits: each frame starts from the previous one, re-detected "
                        "when a fit fails (the rule of aam25d-fit's videos).")
      .def(py::init([](py::object fitter) {
             auto t = std::make_unique<PyTracker>();
             t->fitter_object = fitter;
             t->detector = makeFaceDetector(kDefaultDetector);
             t->tracker = std::make_unique<Tracker>(*fitter.cast<PyFitter&>().fitter, *t->detector);
             return t;
           }),
           py::arg("fitter"))
      .def(
          "track",
          [](PyTracker& t, const py::object& frame_object) {
            const cv::Mat frame = imageFromArray(frame_object, "frame");
            PyFitResult r;
            const PyFitter& f = t.fitter_object.cast<PyFitter&>();
            py::gil_scoped_release release;
            // Frame 0 from dlib's points where dlib can start the model, re-detections by the
            // detector: aam25d-fit's videos under --init auto.
            bool seeded = false;
            if (t.frames == 0)
              if (const std::optional<InitialEstimate> s =
                      f.starts->dlibStart(f.fitter->model(), frame)) {
                t.tracker->seed(*s);
                seeded = true;
              }
            const TrackedFrame tf = t.tracker->track(frame);
            ++t.frames;
            r.init = tf.redetected ? "detector" : (seeded ? "dlib" : "tracked");
            r.fit = tf.fit;
            r.redetected = tf.redetected;
            r.lost = tf.lost;
            r.shape_refit = tf.refitted;
            r.detection = tf.detection;
            return r;
          },
          py::arg("frame"))
      .def("reset",
           [](PyTracker& t) {
             t.tracker->reset();
             t.frames = 0;
           })
      .def(
          "restore",
          [](PyTracker& t, const py::object& previous) {
            t.frames = std::max(t.frames, 1);  // a run continued: not its first frame
            if (previous.is_none()) return t.tracker->restore(FitResult{}, true);
            // A FitResult, or what a caller stored of one: attributes or keys R, t, p, lam.
            // (Lists too, as JSON gives them back.)
            auto field = [&](const char* name) -> py::object {
              const py::object value = py::isinstance<py::dict>(previous)
                                           ? py::object(previous.cast<py::dict>()[name])
                                           : py::object(previous.attr(name));
              return py::module_::import("numpy").attr("asarray")(value, "float64");
            };
            const Fitter& fitter = *t.fitter_object.cast<PyFitter&>().fitter;
            if (fitter.model().is2d())
              throw py::value_error(
                  "restore: a 2D AAM's tracker restarts from a detection (reset)");
            FitResult fit;
            fit.head_pose.pdm_to_camera.R = matrixFromArray(field("R"), 3, 3, "restore's R");
            fit.head_pose.pdm_to_camera.t = matrixFromArray(field("t"), 3, 1, "restore's t");
            const int n = fitter.model().pdm.modeCount();
            const int m = static_cast<int>(fitter.model().appearance.modeCount()) + 2;
            fit.p = matrixFromArray(field("p"), n, 1, "restore's p");
            fit.lambda = matrixFromArray(field("lam"), m, 1, "restore's lam");
            t.tracker->restore(fit, false);
          },
          py::arg("previous"),
          "Continues a video from a frame of an earlier run (a stopped run resumed): the next "
          "frame starts from `previous` (a FitResult, or an object or dict with its R, t, p and "
          "lam) as if it had just been tracked; None: the next frame is re-detected. The "
          "tracker holds nothing else, so the next fit is the one the earlier run would have "
          "made.");
}

}  // namespace
}  // namespace aam25d::python

PYBIND11_MODULE(aam25d, m) {
  using namespace aam25d;
  using namespace aam25d::python;
  m.doc() =
      "2.5D Active Appearance Models: fit a metric 3D face model to images from one calibrated "
      "camera (landmarks, 3D shape in mm, head pose).";
  m.attr("__version__") = kToolVersion;
  py::register_exception<Error>(m, "Error", PyExc_RuntimeError);
  bindModel(m);
  bindFiles(m);
  bindFitResult(m);
  bindFitter(m);
  bindTracker(m);
  bindFitSession(m);
  bindBuild(m);
}
