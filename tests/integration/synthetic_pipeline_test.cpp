// The whole chain on synthetic captures with exact ground truth, through the command-line tools:
// aam25d-synth -> aam25d-calib -> aam25d-build -> aam25d-check-synthetic.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "builder/gpa.h"
#include "common/eigen_json.h"
#include "common/model_file.h"
#include "common/pdm.h"
#include "datasets/synthetic_captures.h"
#include "test_data.h"

namespace aam25d {
namespace {

using test::shellQuoted;

namespace fs = std::filesystem;
using test::runCommand;
using test::toolPath;

// ctest runs each test in its own process, so the chain (about 30 s) runs once, in one test,
// and the checks below are its parts.
class SyntheticPipeline : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::makeScratchDir("synthetic-pipeline");
    std::string out;
    // 30 random faces, a 3-camera rig like the real UTwente one, 0.5 px landmark noise. With two
    // cameras the depth noise (~0.75 mm per landmark at 600 mm) leaves the weakest true mode at
    // 9-11 degrees with 40 faces; three cameras are what such a build should use.
    ASSERT_EQ(
        runCommand(shellQuoted(toolPath("aam25d-synth")) + " -o " + shellQuoted(dir_ + "/cap") +
                       " --faces 30 --cameras 3 --noise 0.5 --seed 21" +
                       // Quick mode (the sanitizer run): half the chessboard views, whose
                       // supersampled renders are most of this test's time.
                       (test::quickMode() ? " --boards 6" : ""),
                   &out),
        0)
        << out;
    ASSERT_EQ(runCommand(shellQuoted(toolPath("aam25d-calib")) + " --cam " +
                             shellQuoted(dir_ + "/cap/calib/cam1") + " --cam " +
                             shellQuoted(dir_ + "/cap/calib/cam2") + " --cam " +
                             shellQuoted(dir_ + "/cap/calib/cam3") +
                             " --board 9x6 --square 25 -o " + shellQuoted(dir_ + "/rig.yml"),
                         &out),
              0)
        << out;
    ASSERT_EQ(runCommand(
                  shellQuoted(toolPath("aam25d-build")) + " --stereo " +
                      shellQuoted(dir_ + "/cap/faces/cam1") + " " +
                      shellQuoted(dir_ + "/cap/faces/cam2") + " " +
                      shellQuoted(dir_ + "/cap/faces/cam3") +
                      // Keep enough modes to compare all four true ones.
                      " --variance 0.99 --calib " + shellQuoted(dir_ + "/rig.yml") + " -o " +
                      shellQuoted(dir_ + "/face.aam25d") + " --report " +
                      shellQuoted(dir_ + "/report.json") +
                      // Camera 1's images again as monocular ones: their fits have known
                      // truth. Not in quick mode (the sanitizer run): they double the images
                      // the instrumented dlib detector measures its box on (a second each);
                      // ImmBuild checks --monocular-style fits and --fits there.
                      (test::quickMode() ? std::string()
                                         : " --monocular " + shellQuoted(dir_ + "/cap/faces/cam1") +
                                               " --fits " + shellQuoted(dir_ + "/fits.json")) +
                      // Quick mode: the prior weight given rather than chosen by held-out
                      // fits (the fitter fixture's build chooses its own in both runs).
                      (test::quickMode() ? " --prior 1000" : ""),
                  &out),
              0)
        << out;
  }
  void TearDown() override { fs::remove_all(dir_); }
  void checkMeanAndModes();
  void checkTriangulation();
  void checkModelFile();
  void checkMonocularFits();
  std::string dir_;
};

void SyntheticPipeline::checkMeanAndModes() {
  std::string out;
  ASSERT_EQ(runCommand(shellQuoted(toolPath("aam25d-check-synthetic")) + " --json --truth " +
                           shellQuoted(dir_ + "/cap/truth.json") + " --model " +
                           shellQuoted(dir_ + "/face.aam25d"),
                       &out),
            0)
      << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  // Against the true mean of the captured faces; the population mean differs by sampling error.
  EXPECT_LT(j["mean_rms_mm"].get<double>(), 1.0) << out;
  ASSERT_GE(j["recovered_modes"].get<int>(), j["true_modes"].get<int>()) << out;
  for (double angle : j["principal_angles_deg"]) EXPECT_LT(angle, 10.0) << out;
}

void SyntheticPipeline::checkTriangulation() {
  std::ifstream in(dir_ + "/report.json");
  const nlohmann::json r = nlohmann::json::parse(in);
  EXPECT_EQ(r["frames"].size(), 30u);
  EXPECT_EQ(r["dropped"].size(), 0u);
  // 0.5 px noise per coordinate, 3 views (6 measurements, 3 unknowns per point): the expected
  // 2D reprojection RMS is 0.5 * sqrt(2 * 3 / 6) = 0.5 px.
  EXPECT_LT(r["rms_all_px"].get<double>(), 0.6);
  EXPECT_GT(r["rms_all_px"].get<double>(), 0.4);
  EXPECT_EQ(r["slid_observations"].get<int>(), 0);  // synthetic contours do not slide
}

void SyntheticPipeline::checkModelFile() {
  const Model m = loadModel(dir_ + "/face.aam25d");
  EXPECT_EQ(m.landmark_count, 68);
  EXPECT_EQ(m.landmark_scheme, "ibug68");
  EXPECT_EQ(m.training_shapes, 30);
  EXPECT_GE(m.shape_variance_kept, 0.99);
  EXPECT_GT(m.triangles.size(), 100u);
  EXPECT_GT(m.base_pose.t.z(), 400);  // faces ~600 mm in front of the rig
  std::string out;
  ASSERT_EQ(runCommand(shellQuoted(toolPath("aam25d-inspect")) + " --json " +
                           shellQuoted(dir_ + "/face.aam25d"),
                       &out),
            0);
  const nlohmann::json j = nlohmann::json::parse(out);
  for (const char* key : {"format_version", "landmarks", "shape_modes", "shape_variance_kept",
                          "mean_shape_mm", "camera", "base_pose", "triangles"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["mean_shape_mm"].size(), 68u);
  EXPECT_EQ(j["camera"]["K"].size(), 3u);
}

// The PDM fitted to one view's noisy landmarks places the face in 3D: compare with the truth.
void SyntheticPipeline::checkMonocularFits() {
  const Model m = loadModel(dir_ + "/face.aam25d");
  const SyntheticCaptureTruth truth = readSyntheticCaptureTruth(dir_ + "/cap/truth.json");
  std::ifstream in(dir_ + "/fits.json");
  const nlohmann::json fits = nlohmann::json::parse(in);
  ASSERT_EQ(fits.size(), truth.faces.size());
  std::vector<double> shape_errors, depth_errors;
  for (size_t i = 0; i < fits.size(); ++i) {
    const RigidTransform pose{matrixFromJson(fits[i]["R"]), vectorFromJson(fits[i]["t"])};
    const Points3 local = shapeInstance(m.pdm, vectorFromJson(fits[i]["p"]));
    Points3 fitted(3, local.cols());
    for (Eigen::Index k = 0; k < local.cols(); ++k) fitted.col(k) = pose.apply(local.col(k));
    const Points3& true_points = truth.faces[i].landmarks3d;
    // The shape (eq. 50 compares shapes after alignment), and where the face is: one view cannot
    // tell a larger face farther away from a smaller one nearer, and the PDM has no scale.
    const Points3 aligned = alignSimilarity(fitted, true_points);
    shape_errors.push_back(std::sqrt((aligned - true_points).squaredNorm() / fitted.cols()));
    // So the fitted depth is the true depth scaled by (model face size / true face size).
    auto size = [](const Points3& P) { return (P.colwise() - P.rowwise().mean()).norm(); };
    const double expected = size(fitted) / size(true_points);
    depth_errors.push_back(std::abs(fitted.row(2).mean() / true_points.row(2).mean() - expected));
    EXPECT_LT(fits[i]["rms_px"].get<double>(), 1.5) << fits[i]["image"];
  }
  std::sort(shape_errors.begin(), shape_errors.end());
  std::sort(depth_errors.begin(), depth_errors.end());
  std::printf(
      "monocular fits: shape RMS after alignment median %.2f mm, max %.2f mm; depth ratio "
      "error (size ambiguity removed) median %.4f, max %.4f\n",
      shape_errors[shape_errors.size() / 2], shape_errors.back(),
      depth_errors[depth_errors.size() / 2], depth_errors.back());
  EXPECT_LT(shape_errors[shape_errors.size() / 2], 2.0);
  EXPECT_LT(depth_errors[depth_errors.size() / 2], 0.005);  // 3 mm at 600 mm
  EXPECT_LT(depth_errors.back(), 0.02);
  EXPECT_EQ(m.appearance.training_textures, 4 * static_cast<int>(truth.faces.size()));
}

TEST_F(SyntheticPipeline, CalibrateBuildAndCompareWithTruth) {
  {
    SCOPED_TRACE("recovered mean and modes");
    checkMeanAndModes();
  }
  {
    SCOPED_TRACE("triangulation");
    checkTriangulation();
  }
  {
    SCOPED_TRACE("model file");
    checkModelFile();
  }
  if (!test::quickMode()) {
    SCOPED_TRACE("monocular fits");
    checkMonocularFits();
  }
}

}  // namespace
}  // namespace aam25d
