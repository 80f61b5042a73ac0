// The whole chain on synthetic captures with exact ground truth, through the command-line tools:
// aam25d-synth -> aam25d-calib -> aam25d-build -> aam25d-check-synthetic.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/model_file.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;
using test::runCommand;
using test::toolPath;

std::string quoted(const std::string& s) { return "'" + s + "'"; }

class SyntheticPipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = test::makeScratchDir("synthetic-pipeline");
    std::string out;
    // 24 random faces, a known 2-camera rig, 0.5 px landmark noise.
    ASSERT_EQ(runCommand(quoted(toolPath("aam25d-synth")) + " -o " + quoted(dir_ + "/cap") +
                             " --faces 24 --cameras 2 --noise 0.5 --seed 21",
                         &out),
              0)
        << out;
    ASSERT_EQ(runCommand(quoted(toolPath("aam25d-calib")) + " --left " + quoted(dir_ + "/cap/calib/cam1") +
                             " --right " + quoted(dir_ + "/cap/calib/cam2") +
                             " --board 9x6 --square 25 -o " + quoted(dir_ + "/rig.yml"),
                         &out),
              0)
        << out;
    ASSERT_EQ(runCommand(quoted(toolPath("aam25d-build")) + " --stereo " +
                             quoted(dir_ + "/cap/faces/cam1") + " " + quoted(dir_ + "/cap/faces/cam2") +
                             " --calib " + quoted(dir_ + "/rig.yml") + " -o " +
                             quoted(dir_ + "/face.aam25d") + " --report " + quoted(dir_ + "/report.json"),
                         &out),
              0)
        << out;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string dir_;
};
std::string SyntheticPipeline::dir_;

TEST_F(SyntheticPipeline, RecoversTheTrueMeanAndModes) {
  std::string out;
  ASSERT_EQ(runCommand(quoted(toolPath("aam25d-check-synthetic")) + " --json --truth " +
                           quoted(dir_ + "/cap/truth.json") + " --model " + quoted(dir_ + "/face.aam25d"),
                       &out),
            0)
      << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_LT(j["mean_rms_mm"].get<double>(), 1.0) << out;
  ASSERT_GE(j["recovered_modes"].get<int>(), j["true_modes"].get<int>()) << out;
  for (double angle : j["principal_angles_deg"]) EXPECT_LT(angle, 10.0) << out;
}

TEST_F(SyntheticPipeline, TriangulatesEveryFrameToTheNoiseLevel) {
  std::ifstream in(dir_ + "/report.json");
  const nlohmann::json r = nlohmann::json::parse(in);
  EXPECT_EQ(r["frames"].size(), 24u);
  EXPECT_EQ(r["dropped"].size(), 0u);
  // 0.5 px noise per coordinate, 2 views, 3 unknowns per point: expected RMS ~ 0.5 * sqrt(1/2).
  EXPECT_LT(r["rms_all_px"].get<double>(), 0.6);
  EXPECT_GT(r["rms_all_px"].get<double>(), 0.2);
}

TEST_F(SyntheticPipeline, ModelFileIsComplete) {
  const Model m = loadModel(dir_ + "/face.aam25d");
  EXPECT_EQ(m.landmark_count, 68);
  EXPECT_EQ(m.landmark_scheme, "ibug68");
  EXPECT_EQ(m.training_shapes, 24);
  EXPECT_GE(m.shape_variance_kept, 0.95);
  EXPECT_GT(m.triangles.size(), 100u);
  EXPECT_GT(m.base_pose.t.z(), 400);  // faces ~600 mm in front of the rig
  std::string out;
  ASSERT_EQ(runCommand(quoted(toolPath("aam25d-inspect")) + " --json " + quoted(dir_ + "/face.aam25d"), &out), 0);
  const nlohmann::json j = nlohmann::json::parse(out);
  for (const char* key : {"format_version", "landmarks", "shape_modes", "shape_variance_kept",
                          "mean_shape_mm", "camera", "base_pose", "triangles"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["mean_shape_mm"].size(), 68u);
  EXPECT_EQ(j["camera"]["K"].size(), 3u);
}

}  // namespace
}  // namespace aam25d
