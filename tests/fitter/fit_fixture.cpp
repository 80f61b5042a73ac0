#include "fit_fixture.h"

#include <Eigen/QR>
#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>

#include "builder/appearance_builder.h"
#include "common/error.h"
#include "common/model_file.h"
#include "datasets/experiment_measures.h"
#include "datasets/landmark_io.h"
#include "datasets/synthetic_render.h"
#include "fitter/internal/pose.h"
#include "test_data.h"

namespace aam25d::test {

namespace fs = std::filesystem;

std::string fitFixtureModelPath() {
  const std::string dir = AAM25D_FIT_FIXTURE_DIR;
  const std::string model = dir + "/face.aam25d";
  if (fs::exists(model)) return model;
  fs::create_directories(dir);
  std::string out;
  const std::string q = "'";
  if (runCommand(q + toolPath("aam25d-synth") + q + " -o " + q + dir + "/cap" + q +
                     " --faces 20 --cameras 2 --noise 0.3 --seed 5 --no-board-images",
                 &out) != 0 ||
      runCommand(q + toolPath("aam25d-build") + q + " --stereo " + q + dir + "/cap/faces/cam1" + q +
                     " " + q + dir + "/cap/faces/cam2" + q + " --calib " + q + dir +
                     "/cap/rig_truth.yml" + q + " -o " + q + model + q,
                 &out) != 0)
    throw Error("building the fitter fixture model failed:\n" + out);
  return model;
}

const Model& fitFixtureModel() {
  static const Model model = loadModel(fitFixtureModelPath());
  return model;
}

std::vector<std::string> fitFixtureCamera1Images() {
  std::vector<std::string> images;
  for (const auto& e :
       fs::directory_iterator(fs::path(fitFixtureModelPath()).parent_path() / "cap/faces/cam1"))
    if (e.path().extension() == ".png") images.push_back(e.path().string());
  std::sort(images.begin(), images.end());
  return images;
}

Model withFeatureLayout(const Model& grey, FeatureType type) {
  Model m = grey;
  m.features = type;
  m.coarse_levels.clear();
  const Eigen::Index N = static_cast<Eigen::Index>(m.base_mesh.pixels.size());
  const Eigen::Index S = N * featureChannels(type);
  const int modes = grey.appearance.modeCount();
  std::mt19937 rng(17);
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd X(S, modes + 2);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = g(rng);
  X.col(modes).setConstant(1);  // the offset image's direction
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(X).householderQ() *
                            Eigen::MatrixXd::Identity(S, modes + 2);
  AppearanceModel& a = m.appearance;
  a.modes = Q.leftCols(modes);
  a.gain_offset = Q.rightCols(2);
  a.mean = Eigen::VectorXd::Zero(S);
  for (Eigen::Index i = 0; i < S; ++i) a.mean[i] = 0.5 + 0.1 * g(rng);
  a.robust_scale = Eigen::VectorXd::Constant(S, 0.3);
  return m;
}

std::vector<TextureSample> fitFixtureTextureSamples() {
  const int count = fitFixtureModel().landmark_count;
  std::vector<TextureSample> samples;
  for (const std::string& image : fitFixtureCamera1Images()) {
    const fs::path pts = fs::path(image).replace_extension(".pts");
    samples.push_back({image, readLandmarks(pts.string(), count).points, 0, -1});
  }
  return samples;
}

const Model& featureFixtureModel(FeatureType type) {
  static std::mutex mutex;
  static std::map<FeatureType, Model> models;
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = models.find(type);
  if (it != models.end()) return it->second;
  Model m = fitFixtureModel();
  const std::vector<TextureSample> samples = fitFixtureTextureSamples();
  AppearanceOptions options;
  options.features = type;
  options.coarse_levels.clear();  // addAppearance replaces the model's levels with none
  // No training fits here, so no residual scales to weigh an outline band by (the fit's
  // per-sample noise falls back to one variance, which the band's random backgrounds defeat).
  options.band = 0;
  m.prior_weight.reset();  // the fallback weight: this model's was chosen for grey
  addAppearance(m, samples, options);
  return models.emplace(type, std::move(m)).first->second;
}

ModelInstance randomInstance(const Model& model, std::mt19937& rng, double shape_sd, double app_sd,
                             double yaw_deg) {
  std::normal_distribution<double> g(0, 1);
  ModelInstance inst;
  const int n = model.pdm.modeCount(), m = model.appearance.modeCount();
  inst.p.resize(n);
  for (int i = 0; i < n; ++i) inst.p[i] = shape_sd * std::sqrt(model.pdm.variances[i]) * g(rng);
  inst.lambda = Eigen::VectorXd::Zero(m + 2);
  for (int i = 0; i < m; ++i)
    inst.lambda[i] = app_sd * std::sqrt(model.appearance.variances[i]) * g(rng);
  // Turn the head about its own centre (the PDM origin) by yaw.
  const Eigen::Matrix3d turn = rotationFromVector(Eigen::Vector3d(0, yaw_deg * M_PI / 180, 0));
  inst.pose = model.base_pose * RigidTransform{turn, Eigen::Vector3d::Zero()};
  return inst;
}

ModelInstance perturbed(const Model& model, const ModelInstance& truth, double k,
                        std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  ModelInstance start = truth;
  perturbParameters(
      k, standardDeviations(model.pdm.variances), standardDeviations(model.appearance.variances),
      [&] { return g(rng); }, &start.p, &start.lambda);
  return start;
}

cv::Mat renderForTest(const Model& model, const ModelInstance& instance, unsigned seed) {
  MeshRenderParams params;
  params.blur_sigma = 0.5;
  params.noise_sigma = 1.0;
  params.noise_seed = seed;
  // A few backgrounds per image size, made once: they cost more than the render itself.
  static std::mutex mutex;
  static std::map<std::pair<int, int>, std::vector<cv::Mat>> backgrounds_by_size;
  cv::Mat background;
  {
    std::lock_guard<std::mutex> lock(mutex);
    std::vector<cv::Mat>& backgrounds =
        backgrounds_by_size[{model.camera.width, model.camera.height}];
    if (backgrounds.empty())
      for (unsigned i = 0; i < 4; ++i)
        backgrounds.push_back(
            makeProceduralBackground(cv::Size(model.camera.width, model.camera.height), 77 + i));
    background = backgrounds[seed % backgrounds.size()];
  }
  return renderModelInstance(model, instance, background, params);
}

}  // namespace aam25d::test
