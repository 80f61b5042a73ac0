// aam25d-build on bad input: a clear message naming the file, a non-zero exit, no output file.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "calib/calibration_io.h"
#include "datasets/landmark_io.h"
#include "test_data.h"
#include "two_camera_rig_fixture.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

class BuildBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::makeScratchDir("build-bad-input");
    const Rig rig = test::twoCameraRig();
    writeRig(dir_ + "/rig.yml", rig);
    rig_ = rig;
    // Three frames of a 5-point "face" seen by both cameras.
    for (int c = 0; c < 2; ++c) {
      fs::create_directories(dir_ + "/" + kCams[c]);
      for (int f = 1; f <= 3; ++f) writeFrame(c, f, 5);
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Frame `frame` of a small non-planar 3D point set, projected exactly into camera `cam`.
  void writeFrame(int cam, int frame, int points) {
    const std::string stem = dir_ + "/" + kCams[cam] + "/img_" + std::to_string(frame);
    // Textured, so that the appearance model has something to model.
    cv::Mat image(240, 320, CV_8UC1);
    cv::randu(image, cv::Scalar(0), cv::Scalar(255));
    cv::imwrite(stem + ".png", image);
    Landmarks2D lm;
    for (int i = 0; i < points; ++i) {
      const Eigen::Vector3d X(60 + 12 * i, -20 + 25 * (i % 2) + frame, 600 + 15 * (i % 3));
      lm.points.push_back(projectPoint(rig_.cameras[cam], rig_.poses[cam].apply(X)));
    }
    writePts(stem + ".pts", lm);
  }
  static constexpr const char* kCams[2] = {"left", "right"};
  Rig rig_;

  // Runs the build; expects exit 1, a message containing `needle`, and no model written.
  void expectRefused(const std::string& needle, const std::string& calib = "") {
    std::string out;
    const std::string cmd = "'" + test::toolPath("aam25d-build") + "' --stereo '" + dir_ +
                            "/left' '" + dir_ + "/right' --calib '" +
                            (calib.empty() ? dir_ + "/rig.yml" : calib) + "' -o '" + dir_ +
                            "/out.aam25d'";
    EXPECT_EQ(test::runCommand(cmd, &out), 1) << out;
    EXPECT_NE(out.find(needle), std::string::npos) << "expected '" << needle << "' in: " << out;
    EXPECT_FALSE(fs::exists(dir_ + "/out.aam25d"));
    for (const auto& e : fs::directory_iterator(dir_))
      EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
  std::string dir_;
};

TEST_F(BuildBadInput, FoldersWithDifferentFrames) {
  fs::remove(dir_ + "/right/img_2.png");
  fs::remove(dir_ + "/right/img_2.pts");
  expectRefused("img_2.png");
}

TEST_F(BuildBadInput, UnreadableImage) {
  std::ofstream(dir_ + "/left/img_3.png") << "this is not a png";
  expectRefused("img_3.png");
}

TEST_F(BuildBadInput, WrongLandmarkCount) {
  writeFrame(1, 2, 4);
  expectRefused("img_2.pts");
}

TEST_F(BuildBadInput, GarbageLandmarkFile) {
  std::ofstream(dir_ + "/left/img_1.pts") << "version: 1\nn_points: 5\n{\n1 2\nx y\n";
  expectRefused("img_1.pts");
}

TEST_F(BuildBadInput, CalibrationMissingKeys) {
  std::ofstream(dir_ + "/bad.yml")
      << "%YAML:1.0\nK1: !!opencv-matrix\n   rows: 3\n   cols: 3\n"
         "   dt: d\n   data: [ 800., 0., 160., 0., 800., 120., 0., 0., 1. ]\n";
  expectRefused("bad.yml", dir_ + "/bad.yml");
}

TEST_F(BuildBadInput, MissingCalibration) { expectRefused("nope.yml", dir_ + "/nope.yml"); }

TEST_F(BuildBadInput, ANegativeOrNonNumericPriorIsAUsageError) {
  for (const char* prior : {"-1", "heavy", "inf"}) {
    std::string out;
    const std::string cmd = "'" + test::toolPath("aam25d-build") + "' --stereo '" + dir_ +
                            "/left' '" + dir_ + "/right' --calib '" + dir_ + "/rig.yml' --prior " +
                            prior + " -o '" + dir_ + "/out.aam25d'";
    EXPECT_EQ(test::runCommand(cmd, &out), 2) << out;
    EXPECT_NE(out.find("--prior"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir_ + "/out.aam25d"));
  }
}

TEST_F(BuildBadInput, BadLevelsAreAUsageError) {
  for (const char* levels : {"8000,2500", "50", "2500,x", ""}) {
    std::string out;
    const std::string cmd = "'" + test::toolPath("aam25d-build") + "' --stereo '" + dir_ +
                            "/left' '" + dir_ + "/right' --calib '" + dir_ +
                            "/rig.yml' --levels '" + levels + "' -o '" + dir_ + "/out.aam25d'";
    EXPECT_EQ(test::runCommand(cmd, &out), 2) << levels << "\n" << out;
    EXPECT_NE(out.find("--levels"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir_ + "/out.aam25d"));
  }
}

TEST_F(BuildBadInput, ValidInputBuilds) {
  std::string out;
  const std::string cmd = "'" + test::toolPath("aam25d-build") + "' --stereo '" + dir_ +
                          "/left' '" + dir_ + "/right' --calib '" + dir_ + "/rig.yml' -o '" + dir_ +
                          "/out.aam25d'";
  EXPECT_EQ(test::runCommand(cmd, &out), 0) << out;
  EXPECT_TRUE(fs::exists(dir_ + "/out.aam25d"));
}

}  // namespace
}  // namespace aam25d
