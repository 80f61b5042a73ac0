// aam25d.build over builder/tools/build_tool.h: aam25d-build's run with its texture passes and
// held-out fits handed to Python objects (python/aam25d_dask_build.py puts them on a Dask
// cluster), and the worker side's pieces: a block of warped textures, one block's share of each
// PCA pass (builder/texture_blocks.h's kernels), a chunk of held-out fits. The build runs
// without the GIL; the adapters take it only to call Python.
#include "python/build_binding.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "builder/prior_selection.h"
#include "builder/texture_blocks.h"
#include "builder/tools/build_tool.h"
#include "builder/training_textures.h"
#include "common/error.h"
#include "common/features.h"
#include "common/image_file.h"
#include "common/model_file.h"
#include "fitter/fitter.h"
#include "fitter/internal/fit_model.h"
#include "python/numpy_convert.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace aam25d::python {
namespace {

// Any 2-D numeric array as doubles (copied).
Eigen::MatrixXd anyMatrix(const py::handle& object, const std::string& what) {
  const auto a = py::array_t<double, py::array::f_style | py::array::forcecast>::ensure(object);
  if (!a || a.ndim() != 2) throw py::value_error(what + " must be a 2-D array of numbers");
  Eigen::MatrixXd m(a.shape(0), a.shape(1));
  std::memcpy(m.data(), a.data(), sizeof(double) * m.size());
  return m;
}

Eigen::VectorXd anyVector(const py::handle& object, const std::string& what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(object);
  if (!a || a.ndim() != 1) throw py::value_error(what + " must be a 1-D array of numbers");
  Eigen::VectorXd v(a.shape(0));
  std::memcpy(v.data(), a.data(), sizeof(double) * v.size());
  return v;
}

// A block of textures: float32, pixels x textures.
Eigen::MatrixXf textureBlock(const py::handle& object) {
  const auto a = py::array_t<float, py::array::f_style | py::array::forcecast>::ensure(object);
  if (!a || a.ndim() != 2)
    throw py::value_error("a texture block must be a 2-D array (pixels, textures)");
  Eigen::MatrixXf m(a.shape(0), a.shape(1));
  std::memcpy(m.data(), a.data(), sizeof(float) * m.size());
  return m;
}

py::array_t<float> blockArray(const Eigen::MatrixXf& m) {
  py::array_t<float, py::array::f_style> a({m.rows(), m.cols()});
  std::memcpy(a.mutable_data(), m.data(), sizeof(float) * m.size());
  return a;
}

py::array_t<int> trianglesArray(const std::vector<Eigen::Vector3i>& triangles) {
  py::array_t<int> a({static_cast<py::ssize_t>(triangles.size()), py::ssize_t{3}});
  auto w = a.mutable_unchecked<2>();
  for (size_t t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) w(t, k) = triangles[t][k];
  return a;
}

std::vector<Eigen::Vector3i> trianglesOf(const py::handle& object) {
  const auto a = py::array_t<int, py::array::c_style | py::array::forcecast>::ensure(object);
  if (!a || a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error("triangles must have shape (n, 3)");
  std::vector<Eigen::Vector3i> t(a.shape(0));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) t[i] = {a.at(i, 0), a.at(i, 1), a.at(i, 2)};
  return t;
}

// A TextureFrameSpec as a dict, and back: what a worker needs to make the frame.
py::dict frameDict(const TextureFrameSpec& f) {
  py::dict d;
  d["vertices"] = toArray(f.vertices);
  d["triangles"] = trianglesArray(f.triangles);
  d["width"] = f.width;
  d["height"] = f.height;
  d["band"] = f.band;
  return d;
}

TextureFrameSpec frameSpec(const py::dict& d) {
  TextureFrameSpec f;
  f.vertices = pointsFromArray(d["vertices"], "frame['vertices']");
  f.triangles = trianglesOf(d["triangles"]);
  f.width = d["width"].cast<int>();
  f.height = d["height"].cast<int>();
  f.band = d["band"].cast<double>();
  return f;
}

py::dict sampleDict(const TextureSample& s) {
  py::dict d;
  d["image"] = s.image;
  d["vertices"] = toArray(s.vertices);
  d["view"] = s.view;
  d["group"] = s.group;
  return d;
}

TextureSample sampleOf(const py::handle& object) {
  const py::dict d = py::reinterpret_borrow<py::dict>(object);
  TextureSample s;
  s.image = d["image"].cast<std::string>();
  s.vertices = pointsFromArray(d["vertices"], "sample['vertices']");
  if (d.contains("view")) s.view = d["view"].cast<int>();
  if (d.contains("group")) s.group = d["group"].cast<int>();
  return s;
}

py::dict heldOutDict(const HeldOutFit& f) {
  py::dict d;
  d["fold"] = f.fold;
  d["image"] = f.image;
  d["truth"] = toArray(f.truth);
  d["start"] = toArray(f.start);
  return d;
}

HeldOutFit heldOutOf(const py::handle& object) {
  const py::dict d = py::reinterpret_borrow<py::dict>(object);
  HeldOutFit f;
  f.fold = d["fold"].cast<int>();
  f.image = d["image"].cast<std::string>();
  f.truth = pointsFromArray(d["truth"], "fit['truth']");
  f.start = pointsFromArray(d["start"], "fit['start']");
  return f;
}

py::dict priorOptionsDict(const PriorSelectionOptions& o) {
  py::dict d;
  d["max_iterations"] = o.max_iterations;
  d["clip_px"] = o.clip_px;
  return d;
}

PriorSelectionOptions priorOptionsOf(const py::dict& d) {
  PriorSelectionOptions o;
  if (d.contains("max_iterations")) o.max_iterations = d["max_iterations"].cast<int>();
  if (d.contains("clip_px")) o.clip_px = d["clip_px"].cast<double>();
  return o;
}

// A Python object with TextureBlocks' methods (python/aam25d_dask_build.py's DaskTextureBlocks)
// as the build's blocks. Each call takes the GIL for the Python call and the conversions only.
class PythonTextureBlocks : public WarpedTextureBlocks {
 public:
  explicit PythonTextureBlocks(py::object blocks) : blocks_(std::move(blocks)) {
    py::gil_scoped_acquire gil;
    count_ = blocks_.attr("count")().cast<int>();
    pixels_ = blocks_.attr("pixels")().cast<int>();
  }
  ~PythonTextureBlocks() override {
    py::gil_scoped_acquire gil;
    blocks_ = py::object();
  }
  int count() const override { return count_; }
  int pixels() const override { return pixels_; }
  Eigen::VectorXd sum() override {
    py::gil_scoped_acquire gil;
    return anyVector(blocks_.attr("sum")(), "blocks.sum()");
  }
  Eigen::MatrixXd gram(const Eigen::VectorXd& mean) override {
    py::gil_scoped_acquire gil;
    return checked(anyMatrix(blocks_.attr("gram")(toArray(mean)), "blocks.gram()"), count_, count_,
                   "gram");
  }
  Eigen::MatrixXd times(const Eigen::VectorXd& mean, const Eigen::MatrixXd& w,
                        double* sum_squares) override {
    py::gil_scoped_acquire gil;
    const py::tuple r = blocks_.attr("times")(toArray(mean), toArray(w), sum_squares != nullptr);
    if (sum_squares) *sum_squares = r[1].cast<double>();
    return checked(anyMatrix(r[0], "blocks.times()"), pixels_, w.cols(), "times");
  }
  Eigen::MatrixXd powerStep(const Eigen::VectorXd& mean, const Eigen::MatrixXd& q) override {
    py::gil_scoped_acquire gil;
    return checked(
        anyMatrix(blocks_.attr("power_step")(toArray(mean), toArray(q)), "blocks.power_step()"),
        pixels_, q.cols(), "power_step");
  }
  Eigen::MatrixXd projectedGram(const Eigen::VectorXd& mean, const Eigen::MatrixXd& q) override {
    py::gil_scoped_acquire gil;
    return checked(anyMatrix(blocks_.attr("projected_gram")(toArray(mean), toArray(q)),
                             "blocks.projected_gram()"),
                   q.cols(), q.cols(), "projected_gram");
  }
  long long reads() const override {
    py::gil_scoped_acquire gil;
    return blocks_.attr("reads")().cast<long long>();
  }
  int outsideSamples() const override {
    py::gil_scoped_acquire gil;
    return blocks_.attr("outside_samples")().cast<int>();
  }

 private:
  static Eigen::MatrixXd checked(Eigen::MatrixXd m, Eigen::Index rows, Eigen::Index cols,
                                 const char* what) {
    if (m.rows() != rows || m.cols() != cols)
      throw Error(std::string("distributed texture PCA: blocks.") + what + "() gave " +
                  std::to_string(m.rows()) + " x " + std::to_string(m.cols()) + ", expected " +
                  std::to_string(rows) + " x " + std::to_string(cols));
    return m;
  }
  py::object blocks_;
  int count_ = 0, pixels_ = 0;
};

// A Python object with rms(weight) as the prior selection's held-out fits.
class PythonHeldOutFits : public HeldOutFits {
 public:
  explicit PythonHeldOutFits(py::object fits, size_t count) : fits_(std::move(fits)), n_(count) {}
  ~PythonHeldOutFits() override {
    py::gil_scoped_acquire gil;
    fits_ = py::object();
  }
  std::vector<double> rms(double weight) override {
    py::gil_scoped_acquire gil;
    std::vector<double> r = fits_.attr("rms")(weight).cast<std::vector<double>>();
    if (r.size() != n_)
      throw Error("distributed prior selection: rms() gave " + std::to_string(r.size()) +
                  " values for " + std::to_string(n_) + " held-out fits");
    return r;
  }

 private:
  py::object fits_;
  size_t n_;
};

// A model's file bytes (saveModel writes files only).
py::bytes modelBytes(const Model& model, const fs::path& dir, int index) {
  const fs::path path = dir / ("fold" + std::to_string(index) + ".aam25d");
  saveModel(model, path.string());
  std::ifstream in(path, std::ios::binary);
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  fs::remove(path);
  return py::bytes(data);
}

// A Python callable for a std::function that the build copies without the GIL (its options
// are copied for the fold models): the copies share one reference, dropped under the GIL.
std::shared_ptr<const py::object> held(py::object callable) {
  return std::shared_ptr<const py::object>(new py::object(std::move(callable)),
                                           [](const py::object* p) {
                                             py::gil_scoped_acquire gil;
                                             delete p;
                                           });
}

// A Python factory of blocks (DaskTextureBlocks) as the builder's; None: the local one.
WarpedTextureBlocksFactory blocksFactory(const py::object& texture_blocks) {
  if (texture_blocks.is_none()) return localWarpedTextureBlocks;
  return [factory = held(texture_blocks)](
             const TextureFrameSpec& frame, const std::vector<TextureSample>& samples,
             double image_blur, FeatureType features, int block_size,
             const SourceTextureBlocks::Progress&) -> std::unique_ptr<WarpedTextureBlocks> {
    py::object blocks;
    {
      py::gil_scoped_acquire gil;
      py::list list;
      for (const TextureSample& s : samples) list.append(sampleDict(s));
      blocks = (*factory)(frameDict(frame), list, image_blur, featureName(features), block_size);
    }
    return std::make_unique<PythonTextureBlocks>(std::move(blocks));
  };
}

BuildExecution executionOf(const py::object& texture_blocks, const py::object& held_out_fits) {
  BuildExecution e;
  if (!texture_blocks.is_none()) e.texture_blocks = blocksFactory(texture_blocks);
  if (!held_out_fits.is_none())
    e.held_out_fits = [factory = held(held_out_fits)](
                          const std::vector<std::shared_ptr<const FitModel>>& models,
                          const std::vector<HeldOutFit>& fits,
                          const PriorSelectionOptions& options) -> std::unique_ptr<HeldOutFits> {
      const fs::path dir = fs::temp_directory_path() /
                           ("aam25d-folds-" + std::to_string(reinterpret_cast<uintptr_t>(&fits)));
      fs::create_directories(dir);
      py::object runner;
      {
        py::gil_scoped_acquire gil;
        py::list model_list, fit_list;
        for (size_t k = 0; k < models.size(); ++k)
          model_list.append(modelBytes(models[k]->model(), dir, static_cast<int>(k)));
        for (const HeldOutFit& f : fits) fit_list.append(heldOutDict(f));
        runner = (*factory)(model_list, fit_list, priorOptionsDict(options));
      }
      fs::remove_all(dir);
      return std::make_unique<PythonHeldOutFits>(std::move(runner), fits.size());
    };
  return e;
}

// kernel(X_b, Q) of a block, the mean and a basis, without the GIL.
py::array_t<double> blockAndBasis(const py::handle& t, const py::handle& mean, const py::handle& q,
                                  Eigen::MatrixXd (*kernel)(const Eigen::MatrixXd&,
                                                            const Eigen::MatrixXd&)) {
  const Eigen::MatrixXf block = textureBlock(t);
  const Eigen::VectorXd mu = anyVector(mean, "mean");
  const Eigen::MatrixXd basis = anyMatrix(q, "q");
  Eigen::MatrixXd r;
  {
    py::gil_scoped_release release;
    r = kernel(texture_block::centred(block, mu), basis);
  }
  return toArray(r);
}

FeatureType featuresNamed(const std::string& name) {
  const std::optional<FeatureType> f = featureTypeNamed(name);
  if (!f) throw py::value_error("features are " + featureNames() + ", not '" + name + "'");
  return *f;
}

}  // namespace

void bindBuild(py::module_& m) {
  m.def(
      "build",
      [](const std::vector<std::string>& args, py::object texture_blocks,
         py::object held_out_fits) {
        std::vector<std::string> argv_strings = {"aam25d-build"};
        argv_strings.insert(argv_strings.end(), args.begin(), args.end());
        std::vector<char*> argv;
        for (std::string& a : argv_strings) argv.push_back(a.data());
        argv.push_back(nullptr);
        const BuildExecution execution = executionOf(texture_blocks, held_out_fits);
        py::gil_scoped_release release;
        return runBuild(static_cast<int>(argv_strings.size()), argv.data(), execution);
      },
      py::arg("args"), py::arg("texture_blocks") = py::none(),
      py::arg("held_out_fits") = py::none(),
      "Runs aam25d-build with these arguments (without the program's name) in this process and "
      "returns its exit status. texture_blocks(frame, samples, image_blur, features, "
      "block_size) returns an object with the methods of builder/texture_blocks.h (count, "
      "pixels, sum, gram, times, power_step, projected_gram, reads, outside_samples) for each "
      "level's textures; held_out_fits(fold_models, fits, options) returns an object whose "
      "rms(weight) gives the prior selection's held-out fits (fold_models: model file bytes). "
      "None runs that part here. Bad arguments raise aam25d.UsageError, bad input aam25d.Error.");

  m.def(
      "texture_frame",
      [](const std::string& model_path, int level) {
        const Model model = loadModel(model_path);
        if (level < -1 || level >= static_cast<int>(model.coarse_levels.size()))
          throw py::value_error("level must be -1 (the finest) or 0.." +
                                std::to_string(model.coarse_levels.size()) + " (coarse)");
        const BaseMeshGeometry& g =
            level < 0 ? model.base_mesh : model.coarse_levels[level].base_mesh;
        if (g.empty()) throw Error(model_path, "has no base mesh (a shape-only model)");
        return frameDict({g.vertices, model.triangles, g.width, g.height, g.band});
      },
      py::arg("model_path"), py::arg("level") = -1,
      "A model level's texture frame as warp_textures and texture_model take it (-1: the "
      "finest level, else coarse level k, coarsest first).");

  m.def(
      "texture_model",
      [](const py::dict& frame, const py::list& samples, double image_blur,
         const std::string& features, const std::string& method, int block_size,
         double variance_fraction, int max_modes, py::object texture_blocks) {
        const TextureFrameSpec spec = frameSpec(frame);
        std::vector<TextureSample> list;
        for (const py::handle& s : samples) list.push_back(sampleOf(s));
        const FeatureType type = featuresNamed(features);
        TexturePcaOptions options;
        options.method = texturePcaMethodFromName(method);
        options.block_size = block_size;
        options.variance_fraction = variance_fraction;
        options.max_modes = max_modes;
        const WarpedTextureBlocksFactory make = blocksFactory(texture_blocks);
        AppearanceModel model;
        TexturePcaReport report;
        {
          py::gil_scoped_release release;
          const std::unique_ptr<WarpedTextureBlocks> blocks =
              make(spec, list, image_blur, type, block_size, {});
          model = textureModel(*blocks, options, &report);
        }
        py::dict d;
        d["mean"] = toArray(model.mean);
        d["modes"] = toArray(model.modes);
        d["variances"] = toArray(model.variances);
        d["variance_kept"] = model.variance_kept;
        d["method"] = texturePcaMethodName(report.method);
        d["sketch_width"] = report.sketch_width;
        d["passes"] = report.passes;
        d["unexplained_bound"] = report.unexplained_bound;
        return d;
      },
      py::arg("frame"), py::arg("samples"), py::arg("image_blur") = 0.0,
      py::arg("features") = "grey", py::arg("method") = "auto", py::arg("block_size") = 256,
      py::arg("variance_fraction") = 0.95, py::arg("max_modes") = -1,
      py::arg("texture_blocks") = py::none(),
      "One level's texture PCA as aam25d-build makes it, here or (texture_blocks, as "
      "aam25d.build takes it) elsewhere: a dict of the mean, modes, variances and the PCA's "
      "report. For measuring builds (scripts/eval/dask_build_scale.py).");

  m.def(
      "build_usage", [] { return std::string(buildUsage()); }, "aam25d-build's --help text.");

  m.def(
      "warp_textures",
      [](const py::dict& frame, const py::list& samples, double image_blur,
         const std::string& features) {
        const TextureFrameSpec spec = frameSpec(frame);
        std::vector<TextureSample> list;
        for (const py::handle& s : samples) list.push_back(sampleOf(s));
        const FeatureType type = featuresNamed(features);
        Eigen::MatrixXf block;
        int outside_samples = 0;
        {
          py::gil_scoped_release release;
          const TextureFrame f = spec.frame();
          block.resize(static_cast<Eigen::Index>(f.pixelCount()) * featureChannels(type),
                       static_cast<Eigen::Index>(list.size()));
          for (size_t k = 0; k < list.size(); ++k) {
            int outside = 0;
            block.col(k) = warpedTexture(f, list[k], image_blur, type, &outside);
            if (outside > 0) ++outside_samples;
          }
          texture_block::check(block, 0, static_cast<int>(block.rows()));
        }
        return py::make_tuple(blockArray(block), outside_samples);
      },
      py::arg("frame"), py::arg("samples"), py::arg("image_blur"), py::arg("features"),
      "The samples' images warped into the frame as aam25d-build warps them: (float32 array "
      "(pixels, samples), how many reached beyond their image).");

  // One block's share of each pass (builder/texture_blocks.h), without the GIL.
  m.def("texture_block_sum", [](const py::handle& t) {
    const Eigen::MatrixXf block = textureBlock(t);
    Eigen::VectorXd s;
    {
      py::gil_scoped_release release;
      s = texture_block::sum(block);
    }
    return toArray(s);
  });
  m.def("texture_block_cross", [](const py::handle& t_row, const py::handle& t_col,
                                  const py::handle& mean) {
    const Eigen::MatrixXf row = textureBlock(t_row), col = textureBlock(t_col);
    const Eigen::VectorXd mu = anyVector(mean, "mean");
    Eigen::MatrixXd r;
    {
      py::gil_scoped_release release;
      r = texture_block::cross(texture_block::centred(row, mu), texture_block::centred(col, mu));
    }
    return toArray(r);
  });
  m.def("texture_block_times",
        [](const py::handle& t, const py::handle& mean, const py::handle& w_rows) {
          const Eigen::MatrixXf block = textureBlock(t);
          const Eigen::VectorXd mu = anyVector(mean, "mean");
          const Eigen::MatrixXd w = anyMatrix(w_rows, "w_rows");
          Eigen::MatrixXd r;
          double sum_squares = 0;
          {
            py::gil_scoped_release release;
            const Eigen::MatrixXd x = texture_block::centred(block, mu);
            sum_squares = x.squaredNorm();
            r = texture_block::times(x, w);
          }
          return py::make_tuple(toArray(r), sum_squares);
        });
  m.def("texture_block_power_step",
        [](const py::handle& t, const py::handle& mean, const py::handle& q) {
          return blockAndBasis(t, mean, q, texture_block::powerStep);
        });
  m.def("texture_block_projected_gram",
        [](const py::handle& t, const py::handle& mean, const py::handle& q) {
          return blockAndBasis(t, mean, q, texture_block::projectedGram);
        });

  m.def(
      "held_out_rms",
      [](const std::string& model_path, const py::list& fits, double weight,
         const py::dict& options) {
        std::vector<HeldOutFit> list;
        for (const py::handle& f : fits) list.push_back(heldOutOf(f));
        const PriorSelectionOptions o = priorOptionsOf(options);
        std::vector<double> rms;
        {
          py::gil_scoped_release release;
          const auto fold = std::make_shared<const FitModel>(loadModel(model_path));
          const Fitter fitter = heldOutFitter(fold, weight, o);
          for (const HeldOutFit& f : list)
            rms.push_back(heldOutFitRms(fitter, readImageFile(f.image, ImageMode::kGrey), f, o));
        }
        return rms;
      },
      py::arg("model_path"), py::arg("fits"), py::arg("weight"), py::arg("options"),
      "The prior selection's held-out fits of one fold model (a model file) under a weight, as "
      "aam25d-build fits them: each fit's landmark RMS, clipped.");
}

}  // namespace aam25d::python
