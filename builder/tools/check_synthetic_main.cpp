// aam25d-check-synthetic: compares a model built from synthetic captures with their ground truth.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "builder/gpa.h"
#include "builder/model_comparison.h"
#include "common/cli.h"
#include "common/error.h"
#include "common/model_file.h"
#include "common/statistics.h"
#include "datasets/synthetic_captures.h"
#include "fitter/fitter.h"

namespace {

using namespace aam25d;

const char* const kUsage =
    "usage: aam25d-check-synthetic --truth DIR/truth.json [--model MODEL] [--fits DIR] [--json]\n"
    "  --model MODEL  the model built from the captures: its mean shape and modes vs the truth\n"
    "  --fits DIR     aam25d-fit's outputs for camera 1's images (FACE.json): the fitted\n"
    "                 landmarks vs the exact projections, one line:\n"
    "                 fit accuracy vs truth: detected D/N, median R px, W % within 2 px\n"
    "                 (N faces, D with a fit, R the median landmark RMS of those, W the share\n"
    "                 of all N within 2 px)\n";

// Camera 1's fits in `dir` against the truth's exact projections; prints the one-line summary.
void checkFits(const SyntheticCaptureTruth& truth, const std::string& dir) {
  const int n = static_cast<int>(truth.faces.size());
  std::vector<double> rms;
  int within = 0;
  for (const SyntheticFace& f : truth.faces) {
    const std::string path = dir + "/" + f.name + ".json";
    std::ifstream in(path);
    if (!in) continue;  // not fitted (no face found in a single-image run)
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      throw Error(path, std::string("not a fit record: ") + e.what());
    }
    if (j.value("status", "") == "no_face") continue;
    const std::vector<Eigen::Vector2d>& exact = f.landmarks2d.at(0);
    const nlohmann::json& lm = j.at("landmarks");
    if (lm.size() != exact.size())
      throw Error(path, "holds " + std::to_string(lm.size()) + " landmarks, the truth " +
                            std::to_string(exact.size()));
    std::vector<Eigen::Vector2d> fitted;
    for (const nlohmann::json& x : lm) fitted.emplace_back(x[0].get<double>(), x[1].get<double>());
    rms.push_back(pointRms(fitted, exact));
    within += rms.back() <= 2.0;
  }
  std::printf("fit accuracy vs truth: detected %zu/%d, median %.2f px, %.0f %% within 2 px\n",
              rms.size(), n, rms.empty() ? 0.0 : median(rms), n ? 100.0 * within / n : 0.0);
}

// The synthetic model restricted to its landmark vertices (rows X, Y, Z of each landmark).
void landmarkRows(const SyntheticCaptureTruth& truth, Eigen::VectorXd* mean,
                  Eigen::MatrixXd* modes) {
  const Eigen::Index V = truth.model.mean.size() / 3;
  const Eigen::Index v = static_cast<Eigen::Index>(truth.landmark_vertices.size());
  mean->resize(3 * v);
  modes->resize(3 * v, truth.model.modes.cols());
  for (int a = 0; a < 3; ++a)
    for (Eigen::Index i = 0; i < v; ++i) {
      (*mean)[a * v + i] = truth.model.mean[a * V + truth.landmark_vertices[i]];
      modes->row(a * v + i) = truth.model.modes.row(a * V + truth.landmark_vertices[i]);
    }
}

int run(int argc, char** argv) {
  ArgList args(argc, argv);
  std::string truth_path, model_path, fits_dir;
  bool json = false;
  while (!args.empty()) {
    const std::string a = args.next();
    if (a == "--truth")
      truth_path = args.value(a);
    else if (a == "--model")
      model_path = args.value(a);
    else if (a == "--fits")
      fits_dir = args.value(a);
    else if (a == "--json")
      json = true;
    else
      throw UsageError("unknown argument '" + a + "'");
  }
  if (truth_path.empty() || (model_path.empty() && fits_dir.empty()))
    throw UsageError("--truth and at least one of --model and --fits are required");
  if (json && model_path.empty())
    throw UsageError("--json reports the model comparison: give --model");
  const SyntheticCaptureTruth truth = readSyntheticCaptureTruth(truth_path);
  if (model_path.empty()) {
    checkFits(truth, fits_dir);
    return 0;
  }
  const Model model = loadModel(model_path);
  Eigen::VectorXd mean;
  Eigen::MatrixXd modes;
  landmarkRows(truth, &mean, &modes);
  const ShapeModelComparison c = compareShapeModels(model.pdm, mean, modes);
  // The captured faces are a sample: their own mean (GPA of the true 3D landmarks) is what the
  // pipeline can recover; the population mean differs from it by the sampling error.
  std::vector<Points3> true_shapes;
  for (const SyntheticFace& f : truth.faces) true_shapes.push_back(f.landmarks3d);
  const GpaResult sample = generalisedProcrustes(true_shapes);
  const Points3 recovered = shapeToPoints(model.pdm.s0);
  const double sample_rms = std::sqrt(
      (alignSimilarity(sample.mean, recovered) - recovered).squaredNorm() / recovered.cols());
  if (json) {
    std::cout << nlohmann::json{{"mean_rms_mm", sample_rms},
                                {"population_mean_rms_mm", c.mean_rms_mm},
                                {"principal_angles_deg", c.principal_angles_deg},
                                {"recovered_modes", model.pdm.modeCount()},
                                {"true_modes", modes.cols()}}
                     .dump(2)
              << "\n";
    return 0;
  }
  std::printf(
      "recovered mean shape vs the true mean of the captured faces: %.3f mm RMS after similarity "
      "alignment\n(vs the synthetic population mean, sampling error included: %.3f mm)\n",
      sample_rms, c.mean_rms_mm);
  std::printf("deformation subspace: %d recovered modes vs %ld true; principal angles (deg):",
              model.pdm.modeCount(), static_cast<long>(modes.cols()));
  for (double a : c.principal_angles_deg) std::printf(" %.2f", a);
  std::printf("\n");
  if (!fits_dir.empty()) checkFits(truth, fits_dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  aam25d::exitOnVersionFlag("aam25d-check-synthetic", argc, argv);
  return aam25d::runTool("aam25d-check-synthetic", kUsage, [&] { return run(argc, argv); });
}
