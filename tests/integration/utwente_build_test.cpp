// The real 3-camera captures (../shared/data/utwente-3cam): dlib landmarks -> calibration from
// session 2 (10 mm squares) -> triangulation -> 3D PDM, through the command-line tools.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/model_file.h"
#include "common/pdm.h"
#include "test_data.h"

namespace aam25d {
namespace {

using test::shellQuoted;

namespace fs = std::filesystem;
using test::runCommand;
using test::toolPath;

TEST(UtwenteBuild, MetricModelFromRealCaptures) {
  const std::string data = test::sharedData("utwente-3cam");
  if (!fs::is_directory(data)) GTEST_SKIP() << "no real data at " << data;
  const std::string dir = test::makeScratchDir("utwente");
  const char* subjects[] = {"subject1", "subject2", "subject4"};
  const char* cams[] = {"left", "middle", "right"};
  std::string out, stereo;
  for (const char* s : subjects) {
    // Copies of the images (the shared data is read-only), then landmarks beside them.
    for (const char* c : cams) {
      fs::create_directories(dir + "/" + s + "/" + c);
      for (const auto& e : fs::directory_iterator(data + "/" + s + "/" + c))
        fs::copy_file(e.path(), dir + "/" + s + "/" + c + "/" + e.path().filename().string());
    }
    ASSERT_EQ(runCommand(shellQuoted(toolPath("aam25d-landmark")) + " " +
                             shellQuoted(dir + "/" + s + "/left") + " " +
                             shellQuoted(dir + "/" + s + "/middle") + " " +
                             shellQuoted(dir + "/" + s + "/right"),
                         &out),
              0)
        << out;
    stereo += " --stereo " + shellQuoted(dir + "/" + s + "/left") + " " +
              shellQuoted(dir + "/" + s + "/middle") + " " + shellQuoted(dir + "/" + s + "/right");
  }
  // Session 2 is the one that matches the face captures (README, data section).
  const std::string cal = data + "/calibration2";
  ASSERT_EQ(runCommand(shellQuoted(toolPath("aam25d-calib")) + " --cam " +
                           shellQuoted(cal + "/left") + " --cam " + shellQuoted(cal + "/middle") +
                           " --cam " + shellQuoted(cal + "/right") +
                           " --board 9x6 --square 10 -o " + shellQuoted(dir + "/rig.yml"),
                       &out),
            0)
      << out;
  // subject1's middle camera has other frame numbers than its left and right: those frames are
  // triangulated from left and right only.
  ASSERT_EQ(
      runCommand(shellQuoted(toolPath("aam25d-build")) + stereo + " --partial-frames --calib " +
                     shellQuoted(dir + "/rig.yml") + " -o " + shellQuoted(dir + "/face.aam25d") +
                     " --report " + shellQuoted(dir + "/report.json") +
                     // Quick mode (the sanitizer run): the prior weight given rather than chosen
                     // by held-out fits, as the IMM and synthetic builds there.
                     (test::quickMode() ? " --prior 1000" : ""),
                 &out),
      0)
      << out;
  std::ifstream in(dir + "/report.json");
  const nlohmann::json r = nlohmann::json::parse(in);
  // Every frame that landmarks: 5 per subject (subject1's odd middle frames have no partner).
  EXPECT_EQ(r["frames"].size() + r["dropped"].size(), 15u) << out;
  EXPECT_LT(r["rms_all_px"].get<double>(), 3.0) << out;
  EXPECT_LT(r["rms_inner_px"].get<double>(), 2.0) << out;
  // Slid contour observations are few and only on the contour.
  EXPECT_LT(r["slid_observations"].get<int>(), 0.1 * r["observations"].get<int>()) << out;
  const double ipd = r["inter_pupillary_mm"].get<double>();
  EXPECT_GT(ipd, 55.0) << out;
  EXPECT_LT(ipd, 72.0) << out;

  const Model m = loadModel(dir + "/face.aam25d");
  EXPECT_EQ(m.landmark_count, 68);
  EXPECT_EQ(m.camera.width, 1024);
  EXPECT_NEAR(interPupillaryDistance(m), ipd, 1e-9);
  // The appearance model: one texture per annotated view, about 25,000 pixels, and the modes
  // with the gain/offset images form an orthonormal set.
  EXPECT_EQ(m.appearance.training_textures,
            41);  // 3 x 5 frames x 3 views, less subject1's 4 middle
  EXPECT_NEAR(static_cast<double>(m.base_mesh.pixels.size()), 25000.0, 1250.0);
  ASSERT_GT(m.appearance.modeCount(), 0);
  Eigen::MatrixXd A(m.appearance.modes.rows(), m.appearance.modeCount() + 2);
  A << m.appearance.modes, m.appearance.gain_offset;
  EXPECT_LT(
      (A.transpose() * A - Eigen::MatrixXd::Identity(A.cols(), A.cols())).cwiseAbs().maxCoeff(),
      1e-6);
  EXPECT_GT(m.appearance.mean.mean(), 30.0);  // a lit face, not an empty warp
  EXPECT_LT(m.appearance.mean.mean(), 220.0);
  // The faces sit about half a metre from the left camera.
  EXPECT_GT(m.base_pose.t.z(), 350.0);
  EXPECT_LT(m.base_pose.t.z(), 700.0);
  // The pictures a person looks at: figure 2's mode panels and the mean appearance.
  ASSERT_EQ(
      runCommand(shellQuoted(toolPath("aam25d-inspect")) + " " + shellQuoted(dir + "/face.aam25d") +
                     " --pictures " + shellQuoted(dir + "/pics"),
                 &out),
      0)
      << out;
  const cv::Mat mean_texture = cv::imread(dir + "/pics/mean_appearance.png", cv::IMREAD_GRAYSCALE);
  EXPECT_EQ(mean_texture.cols, 2 * m.base_mesh.width);
  EXPECT_TRUE(fs::exists(dir + "/pics/appearance_mode_1.png"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aam25d
