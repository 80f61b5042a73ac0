#include "calib/rig_calibration.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <random>

#include "calib/calibration_io.h"
#include "common/error.h"
#include "test_data.h"

namespace aam25d {
namespace {

using test::shellQuoted;
namespace fs = std::filesystem;

std::vector<std::vector<std::string>> openCvPairs() {
  std::vector<std::vector<std::string>> frames;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    char l[32], r[32];
    std::snprintf(l, sizeof l, "left%02d.jpg", i);
    std::snprintf(r, sizeof r, "right%02d.jpg", i);
    frames.push_back({test::sharedData(std::string("stereo-chessboard/") + l),
                      test::sharedData(std::string("stereo-chessboard/") + r)});
  }
  return frames;
}

// Synthetic two-camera rig viewing a 9x6 board (25 mm) from several poses; returns the
// detections and fills the true rig.
BoardDetections syntheticDetections(Rig* truth, int num_frames, double noise_px) {
  const cv::Size board(9, 6);
  const auto object = chessboardObjectPoints(board, 25.0);
  cv::Matx33d K1(800, 0, 320, 0, 800, 240, 0, 0, 1), K2(820, 0, 330, 0, 815, 235, 0, 0, 1);
  cv::Mat D1 = (cv::Mat_<double>(1, 5) << -0.2, 0.1, 0.001, -0.001, 0.0);
  cv::Mat D2 = (cv::Mat_<double>(1, 5) << -0.15, 0.05, -0.0005, 0.001, 0.0);
  const cv::Vec3d rig_r(0.02, -0.15, 0.01), rig_t(-120, 2, 5);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, noise_px);
  BoardDetections det;
  det.image_sizes = {cv::Size(640, 480), cv::Size(640, 480)};
  for (int f = 0; f < num_frames; ++f) {
    const double a = 0.35 * std::sin(1.3 * f), b = 0.35 * std::cos(0.9 * f);
    cv::Vec3d r1(a, b, 0.1 * f), t1(-100 + 5 * f, -60 + 3 * (f % 4), 600 + 20 * (f % 5));
    cv::Matx33d R1, Rr, R2;
    cv::Rodrigues(r1, R1);
    cv::Rodrigues(rig_r, Rr);
    R2 = Rr * R1;
    cv::Vec3d r2, t2 = Rr * t1 + rig_t;
    cv::Rodrigues(R2, r2);
    std::vector<cv::Point2f> p1, p2;
    cv::projectPoints(object, r1, t1, K1, D1, p1);
    cv::projectPoints(object, r2, t2, K2, D2, p2);
    for (auto* pts : {&p1, &p2})
      for (auto& p : *pts) p += cv::Point2f(noise(rng), noise(rng));
    det.corners.push_back({p1, p2});
  }
  truth->cameras.resize(2);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      truth->cameras[0].K(i, j) = K1(i, j);
      truth->cameras[1].K(i, j) = K2(i, j);
    }
  cv::Matx33d Rr;
  cv::Rodrigues(rig_r, Rr);
  truth->poses.resize(2);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) truth->poses[1].R(i, j) = Rr(i, j);
    truth->poses[1].t[i] = rig_t[i];
  }
  return det;
}

TEST(RigCalibrationTest, RecoversSyntheticRig) {
  Rig truth;
  BoardDetections det = syntheticDetections(&truth, 12, 0.1);
  CalibrationParams params;
  params.fix_k3 = true;
  CalibrationReport report;
  Rig rig = calibrateRigFromDetections(det, params, {"left", "right"}, &report);
  ASSERT_EQ(rig.size(), 2u);
  EXPECT_LT(rig.rms, 0.2);
  EXPECT_TRUE(report.refined);
  for (size_t c = 0; c < 2; ++c)
    EXPECT_LT((rig.cameras[c].K - truth.cameras[c].K).cwiseAbs().maxCoeff(), 3.0) << c;
  EXPECT_LT((rig.poses[1].t - truth.poses[1].t).norm(), 1.0);
  EXPECT_LT((rig.poses[1].R - truth.poses[1].R).norm(), 5e-3);  // ~0.2 degrees
  EXPECT_NEAR(report.baselines_mm[1], truth.poses[1].t.norm(), 1.0);
  ASSERT_EQ(report.view_rms.size(), 2u);
  EXPECT_EQ(report.view_rms[0].size(), 12u);
}

TEST(RigCalibrationTest, ReversedCornerOrderInOneViewIsRepaired) {
  Rig truth;
  BoardDetections det = syntheticDetections(&truth, 10, 0.1);
  std::reverse(det.corners[3][1].begin(), det.corners[3][1].end());
  CalibrationParams params;
  params.fix_k3 = true;
  CalibrationReport report;
  Rig rig = calibrateRigFromDetections(det, params, {"left", "right"}, &report);
  EXPECT_LT(rig.rms, 0.2);
  EXPECT_LT((rig.poses[1].t - truth.poses[1].t).norm(), 1.0);
  EXPECT_FALSE(report.warnings.empty());
}

TEST(RigCalibrationTest, TooFewSharedViewsNamesTheCamera) {
  Rig truth;
  BoardDetections det = syntheticDetections(&truth, 8, 0.1);
  // Camera 2 sees the board only in frames camera 1 misses, apart from two.
  for (size_t f = 0; f < 8; ++f) {
    if (f < 2) continue;
    if (f % 2)
      det.corners[f][0].clear();
    else
      det.corners[f][1].clear();
  }
  CalibrationParams params;
  params.fix_k3 = true;
  try {
    calibrateRigFromDetections(det, params, {"/data/left", "/data/right"});
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/data/right"), std::string::npos) << e.what();
  }
}

TEST(RigCalibrationTest, UnreadableImagesNameTheFiles) {
  const std::string dir = test::makeScratchDir("calib-rig");
  std::ofstream(dir + "/a.jpg") << "not an image";
  std::ofstream(dir + "/b.jpg") << "not an image";
  try {
    calibrateRig({{dir + "/a.jpg", dir + "/b.jpg"}});
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a.jpg"), std::string::npos) << e.what();
  }
}

TEST(RigCalibrationTest, OpenCvStereoSample) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  CalibrationParams params;  // square 25: translations in the sample's arbitrary unit x 1000
  CalibrationReport report;
  Rig rig = calibrateRig(openCvPairs(), params, &report);
  ASSERT_EQ(rig.size(), 2u);
  EXPECT_LT(rig.rms, 0.5);
  EXPECT_EQ(report.stereo_views[1], 13);
  const std::string ref = test::sharedData("stereo-chessboard/intrinsics.yml");
  for (int i = 1; i <= 2; ++i) {
    const double fx_ref = readCameraIntrinsics(ref, i).K(0, 0);
    EXPECT_NEAR(rig.cameras[i - 1].K(0, 0), fx_ref, 0.02 * fx_ref) << "camera " << i;
    EXPECT_NEAR(rig.cameras[i - 1].K(1, 1), fx_ref, 0.02 * fx_ref) << "camera " << i;
    EXPECT_EQ(rig.cameras[i - 1].width, 640);
  }
  // The sample rig is side by side, about 3.3 squares apart.
  EXPECT_NEAR(report.baselines_mm[1], 3.33 * 25, 5.0);
  EXPECT_GT(std::abs(rig.poses[1].t.x()), 5 * std::abs(rig.poses[1].t.y()));
}

// --- the aam25d-calib tool ---

std::string copySample(const std::string& root, const std::string& prefix, const std::string& sub,
                       int skip = -1) {
  const std::string dir = root + "/" + sub;
  fs::create_directories(dir);
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    if (i == skip) continue;
    char name[32];
    std::snprintf(name, sizeof name, "%s%02d.jpg", prefix.c_str(), i);
    fs::copy_file(test::sharedData(std::string("stereo-chessboard/") + name), dir + "/" + name);
  }
  return dir;
}

TEST(CalibToolTest, CalibratesTheOpenCvSample) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  ASSERT_TRUE(fs::exists(test::toolPath("aam25d-calib"))) << "build aam25d-calib first";
  const std::string root = test::makeScratchDir("calib-tool") + "/with space";
  const std::string left = copySample(root, "left", "left cam");
  const std::string right = copySample(root, "right", "right cam");
  const std::string out = root + "/rig.yml";
  std::string output;
  int rc = test::runCommand(shellQuoted(test::toolPath("aam25d-calib")) + " --left " +
                                shellQuoted(left) + " --right " + shellQuoted(right) +
                                " --board 9x6 --square 25 -o " + shellQuoted(out),
                            &output);
  ASSERT_EQ(rc, 0) << output;
  EXPECT_NE(output.find("baseline"), std::string::npos) << output;
  Rig rig = readRig(out);
  EXPECT_EQ(rig.size(), 2u);
  EXPECT_LT(rig.rms, 0.5);
}

// One camera: the OpenCV sample's left camera alone. The same file keys as a rig of one camera,
// readable as aam25d-fit --camera reads it; fx within 2 % of the sample's intrinsics.yml.
TEST(CalibToolTest, CalibratesOneCamera) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  ASSERT_TRUE(fs::exists(test::toolPath("aam25d-calib"))) << "build aam25d-calib first";
  const std::string root = test::makeScratchDir("calib-tool-one");
  const std::string left = copySample(root, "left", "left");
  const std::string out = root + "/camera.yml";
  std::string output;
  const int rc = test::runCommand(shellQuoted(test::toolPath("aam25d-calib")) + " --cam " +
                                      shellQuoted(left) + " -o " + shellQuoted(out),
                                  &output);
  ASSERT_EQ(rc, 0) << output;
  EXPECT_EQ(output.find("baseline"), std::string::npos) << output;
  const Rig rig = readRig(out);
  ASSERT_EQ(rig.size(), 1u);
  EXPECT_LT(rig.rms, 0.5);
  const double fx_ref =
      readCameraIntrinsics(test::sharedData("stereo-chessboard/intrinsics.yml"), 1).K(0, 0);
  const Camera camera = readCameraIntrinsics(out, 1);
  std::printf("left camera alone: fx %.2f fy %.2f (intrinsics.yml fx %.2f), RMS %.3f px\n",
              camera.K(0, 0), camera.K(1, 1), fx_ref, rig.rms);
  EXPECT_NEAR(camera.K(0, 0), fx_ref, 0.02 * fx_ref);
  EXPECT_EQ(camera.width, 640);
  EXPECT_EQ(camera.height, 480);
  cv::FileStorage fs(out, cv::FileStorage::READ);
  for (const char* key : {"K1", "D1", "R1", "T1", "image_size", "rms", "camera_rms"})
    EXPECT_FALSE(fs[key].empty()) << key << " missing in " << out;
}

// No folder, or --left without --right: usage errors (exit 2), nothing written.
TEST(CalibToolTest, NoCameraOrAHalfPairIsAUsageError) {
  ASSERT_TRUE(fs::exists(test::toolPath("aam25d-calib"))) << "build aam25d-calib first";
  const std::string root = test::makeScratchDir("calib-tool-usage");
  const std::string out = root + "/rig.yml";
  const std::string tool = shellQuoted(test::toolPath("aam25d-calib"));
  std::string output;
  EXPECT_EQ(test::runCommand(tool + " -o " + shellQuoted(out), &output), 2) << output;
  EXPECT_EQ(
      test::runCommand(tool + " --left " + shellQuoted(root) + " -o " + shellQuoted(out), &output),
      2)
      << output;
  EXPECT_NE(output.find("--right"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CalibToolTest, UnmatchedFramesFailWithoutOutput) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  ASSERT_TRUE(fs::exists(test::toolPath("aam25d-calib"))) << "build aam25d-calib first";
  const std::string root = test::makeScratchDir("calib-tool");
  const std::string left = copySample(root, "left", "left");
  const std::string right = copySample(root, "right", "right", 5);  // right05.jpg removed
  const std::string out = root + "/rig.yml";
  std::string output;
  int rc = test::runCommand(shellQuoted(test::toolPath("aam25d-calib")) + " --left " +
                                shellQuoted(left) + " --right " + shellQuoted(right) + " -o " +
                                shellQuoted(out),
                            &output);
  EXPECT_NE(rc, 0) << output;
  EXPECT_NE(output.find("left05.jpg"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(out));
  // --partial drops the unmatched frame and calibrates from the rest.
  rc = test::runCommand(shellQuoted(test::toolPath("aam25d-calib")) + " --left " +
                            shellQuoted(left) + " --right " + shellQuoted(right) +
                            " --partial -o " + shellQuoted(out),
                        &output);
  EXPECT_EQ(rc, 0) << output;
  EXPECT_TRUE(fs::exists(out));
}

TEST(CalibToolTest, NoBoardAnywhereFailsWithoutOutput) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  ASSERT_TRUE(fs::exists(test::toolPath("aam25d-calib"))) << "build aam25d-calib first";
  const std::string root = test::makeScratchDir("calib-tool");
  fs::create_directories(root + "/a");
  fs::create_directories(root + "/b");
  for (int i = 1; i <= 3; ++i) {
    const std::string name = "0" + std::to_string(i) + "-1m.jpg";
    fs::copy_file(test::sharedData("imm/" + name), root + "/a/face_" + std::to_string(i) + ".jpg");
    fs::copy_file(test::sharedData("imm/" + name), root + "/b/face_" + std::to_string(i) + ".jpg");
  }
  const std::string out = root + "/rig.yml";
  std::string output;
  int rc = test::runCommand(shellQuoted(test::toolPath("aam25d-calib")) + " --cam " +
                                shellQuoted(root + "/a") + " --cam " + shellQuoted(root + "/b") +
                                " -o " + shellQuoted(out),
                            &output);
  EXPECT_EQ(rc, 1) << output;
  EXPECT_NE(output.find("chessboard"), std::string::npos) << output;
  EXPECT_NE(output.find("face_1.jpg"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CalibToolTest, UsageErrorsExitTwo) {
  ASSERT_TRUE(fs::exists(test::toolPath("aam25d-calib"))) << "build aam25d-calib first";
  const std::string tool = shellQuoted(test::toolPath("aam25d-calib"));
  EXPECT_EQ(test::runCommand(tool + " --left a --right b"), 2);  // no -o
  EXPECT_EQ(test::runCommand(tool + " --left a --right b --board 9 -o x.yml"), 2);
  EXPECT_EQ(test::runCommand(tool + " --left a -o x.yml"), 2);  // one camera
  EXPECT_EQ(test::runCommand(tool + " --bogus"), 2);
  std::string output;
  EXPECT_EQ(test::runCommand(tool + " --left /nonexistent/l --right /nonexistent/r -o " +
                                 test::makeScratchDir("calib-tool") + "/x.yml",
                             &output),
            1);
  EXPECT_NE(output.find("/nonexistent/l"), std::string::npos) << output;
}

}  // namespace
}  // namespace aam25d
