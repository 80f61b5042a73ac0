// The fitter's entry (fitter/fitter.h Fitter::fit and Fitter::describe) with a valid model and a
// fuzzed image and start. Two small models, built once from the committed model files (a 2.5D
// one from aam25d-synth + aam25d-build --mesh-width 24, a 2D one from eight IMM images with
// aam25d-build --2d; docs/fuzzing.md says how), are loaded at the first input; the 2.5D
// model's camera is scaled to 128 x 96 so a fit stays cheap.
//
// Input: [model][algorithm][iterations][flags][numbers...][image bytes...]. Numbers are the
// start's pose (rotation vector, translation; 2D: similarity), its shape parameters p and, with
// a flag, its appearance lambda: small scaled values, or with a flag raw doubles (NaN, Inf,
// 1e308 included). The image is 8-bit or float, grey or BGR, of the camera's size (or, with a
// flag, of a wrong size), filled cyclically from the remaining bytes.
//
// fit() must return a status, or throw aam25d::Error (wrong image size, a 2D algorithm on a 2.5D
// model, ...); the result's status must be one of the four.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <opencv2/core.hpp>

#include "common/error.h"
#include "common/model_file.h"
#include "fitter/camera_rescale.h"
#include "fitter/fitter.h"
#include "fitter/internal/fitter_internals.h"
#include "fitter/internal/shape2d.h"
#include "fuzz_support.h"

namespace {

using aam25d::fuzz::Bytes;

struct Loaded {
  aam25d::Model model;
  std::shared_ptr<const aam25d::FitModel> fit_model;
};

std::string modelPath(const char* env, const char* fallback) {
  const char* p = std::getenv(env);
  return p && *p ? p : fallback;
}

const Loaded& loaded(bool two_d) {
  static const Loaded models[2] = {
      [] {
        Loaded l;
        const aam25d::Model m =
            aam25d::loadModel(modelPath("AAM25D_FUZZ_FIT_MODEL", AAM25D_FUZZ_FIT_MODEL));
        l.model = aam25d::withCameraSize(m, m.camera.width / 8, m.camera.height / 8);
        l.fit_model = aam25d::FitterInternals::fitModel(aam25d::Fitter(l.model));
        return l;
      }(),
      [] {
        Loaded l;
        l.model =
            aam25d::loadModel(modelPath("AAM25D_FUZZ_FIT_MODEL_2D", AAM25D_FUZZ_FIT_MODEL_2D));
        l.model.camera.width = 96;  // a 2D model fits images of any size: take a small one
        l.model.camera.height = 96;
        aam25d::Params po;
        po.algorithm = aam25d::Algorithm::kPo2d;  // a 2D model's Fitter wants a 2D algorithm
        l.fit_model = aam25d::FitterInternals::fitModel(aam25d::Fitter(l.model, po));
        return l;
      }()};
  return models[two_d ? 1 : 0];
}

// A small value in [-scale, scale], or with `raw` any double.
double number(Bytes& in, bool raw, double scale) {
  if (raw) return in.f64();
  return static_cast<int16_t>(in.u16()) / 32768.0 * scale;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Bytes in(data, size);
  const bool two_d = in.u8() & 1;
  const Loaded& l = loaded(two_d);
  const aam25d::Model& model = l.model;

  aam25d::Params params;
  params.algorithm = static_cast<aam25d::Algorithm>(in.u8() % 10);
  params.max_iterations = 1 + in.u8() % 5;
  const uint8_t flags = in.u8();
  const bool raw = flags & 1;
  const bool with_lambda = flags & 2;
  const bool describe = flags & 4;
  const bool wrong_size = (flags & 0x38) == 0x38;  // 1 in 8
  params.robust_scale =
      (flags & 0x40) ? aam25d::RobustScale::kModelMad : aam25d::RobustScale::kFraction;
  params.efficient_gradient = static_cast<aam25d::EfficientGradient>((flags >> 7) + in.u8() % 2);
  params.occlusion_test = in.u8() & 1;
  // AAM25D_FUZZ_NO_OCCLUSION=1 keeps the robust fitters' occlusion test off. Its depth buffer was
  // not bounded by the image before 74033b4 (docs/fuzzing.md, finding 4), and those slow inputs
  // stopped every run; kept to repeat the runs of that time.
  static const bool no_occlusion = std::getenv("AAM25D_FUZZ_NO_OCCLUSION") != nullptr;
  if (no_occlusion) params.occlusion_test = false;

  aam25d::InitialEstimate start;
  if (two_d) {
    // The mean shape centred in the image at about half its width, then perturbed.
    const Eigen::VectorXd& s0 = model.pdm2d.s0;
    const double extent = s0.cwiseAbs().maxCoeff();
    aam25d::Similarity2d N;
    N.A *= 0.5 * model.camera.width / 2 / extent * (1 + number(in, raw, 0.5));
    N.A(0, 1) = number(in, raw, 0.5);
    N.A(1, 0) = -N.A(0, 1);
    N.t = Eigen::Vector2d(model.camera.width / 2.0 + number(in, raw, 20),
                          model.camera.height / 2.0 + number(in, raw, 20));
    start.similarity = aam25d::similarityParameters(model.pdm2d, N);
  } else {
    Eigen::Vector3d w, t;
    for (int k = 0; k < 3; ++k) w[k] = number(in, raw, 0.6);
    for (int k = 0; k < 3; ++k) t[k] = number(in, raw, 40);
    aam25d::RigidTransform delta;
    const double angle = w.norm();
    if (angle > 0) delta.R = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
    if (!std::isfinite(angle)) delta.R.setConstant(w.sum());  // NaN/Inf reach the fitter as such
    delta.t = t;
    start.pose = delta * model.base_pose;
  }
  const int n = model.shapeModeCount();
  const Eigen::VectorXd& var = two_d ? model.pdm2d.variances : model.pdm.variances;
  start.p.resize(n);
  for (int i = 0; i < n; ++i) start.p[i] = number(in, raw, 3 * std::sqrt(var[i]));
  if (with_lambda) {
    const int m = model.appearance.modeCount() + 2;
    start.lambda.resize(m);
    for (int i = 0; i < m; ++i) start.lambda[i] = number(in, raw, 50);
  }

  static const int kTypes[] = {CV_8UC1, CV_8UC3, CV_32FC1, CV_32FC3};
  const int type = kTypes[in.u8() % 4];
  int width = model.camera.width, height = model.camera.height;
  if (wrong_size) {
    width = 1 + in.u8() % 200;
    height = 1 + in.u8() % 200;
  }
  cv::Mat image(height, width, type, cv::Scalar::all(0));
  const size_t image_bytes = image.total() * image.elemSize();
  if (in.remaining() > 0) {
    uint8_t* dst = image.ptr<uint8_t>();
    for (size_t i = 0; i < image_bytes; ++i) dst[i] = in.rest()[i % in.remaining()];
  }

  try {
    const aam25d::Fitter fitter = aam25d::FitterInternals::sharing(l.fit_model, params);
    const aam25d::FitResult r = describe ? fitter.describe(image, start) : fitter.fit(image, start);
    switch (r.status) {
      case aam25d::FitStatus::kConverged:
      case aam25d::FitStatus::kIterationLimit:
      case aam25d::FitStatus::kDiverged:
      case aam25d::FitStatus::kNoFace:
        break;
      default:
        std::abort();
    }
    if (r.iterations > params.max_iterations) std::abort();  // the iteration bound holds
  } catch (const aam25d::Error&) {
  }
  return 0;
}
