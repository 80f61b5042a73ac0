// The real 3-camera captures (../shared/data/utwente-3cam): dlib landmarks -> calibration from
// session 2 (10 mm squares) -> triangulation -> 3D PDM, through the command-line tools.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/model_file.h"
#include "common/pdm.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;
using test::runCommand;
using test::toolPath;

std::string q(const std::string& s) { return "'" + s + "'"; }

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
    ASSERT_EQ(runCommand(q(toolPath("aam25d-landmark")) + " " + q(dir + "/" + s + "/left") + " " +
                             q(dir + "/" + s + "/middle") + " " + q(dir + "/" + s + "/right"),
                         &out),
              0)
        << out;
    stereo += " --stereo " + q(dir + "/" + s + "/left") + " " + q(dir + "/" + s + "/middle") + " " +
              q(dir + "/" + s + "/right");
  }
  // Session 2 is the one that matches the face captures (README, data section).
  const std::string cal = data + "/calibration2";
  ASSERT_EQ(runCommand(q(toolPath("aam25d-calib")) + " --cam " + q(cal + "/left") + " --cam " +
                           q(cal + "/middle") + " --cam " + q(cal + "/right") +
                           " --board 9x6 --square 10 -o " + q(dir + "/rig.yml"),
                       &out),
            0)
      << out;
  // subject1's middle camera has other frame numbers than its left and right: those frames are
  // triangulated from left and right only.
  ASSERT_EQ(runCommand(q(toolPath("aam25d-build")) + stereo + " --partial-frames --calib " +
                           q(dir + "/rig.yml") + " -o " + q(dir + "/face.aam25d") + " --report " +
                           q(dir + "/report.json"),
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
  // The faces sit about half a metre from the left camera.
  EXPECT_GT(m.base_pose.t.z(), 350.0);
  EXPECT_LT(m.base_pose.t.z(), 700.0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aam25d
