#include "calib/calibration_io.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>

#include "calib/calibration_text.h"
#include "common/error.h"
#include "test_data.h"

namespace aam25d {
namespace {

Rig makeRig() {
  Rig rig;
  Camera a;
  a.K << 800, 0, 320, 0, 810, 240, 0, 0, 1;
  a.D = Eigen::VectorXd(5);
  a.D << -0.1, 0.05, 0.001, -0.002, 0.01;
  a.width = 640;
  a.height = 480;
  Camera b = a;
  b.K(0, 0) = 790;
  b.width = 1024;
  b.height = 768;
  rig.cameras = {a, b};
  RigidTransform pose;
  pose.R = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.2, 1, 0).normalized()).toRotationMatrix();
  pose.t = Eigen::Vector3d(-120.5, 1.5, 3.25);
  rig.poses = {RigidTransform(), pose};
  rig.rms = 0.25;
  rig.camera_rms = {0.2, 0.3};
  return rig;
}

// Writes a YAML file with the given text, for malformed-input tests.
std::string writeText(const std::string& dir, const std::string& name, const std::string& text) {
  std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// Expects readRig(path) to throw an Error whose message contains every fragment.
void expectReadError(const std::string& path, const std::vector<std::string>& fragments) {
  try {
    readRig(path);
    FAIL() << "no error for " << path;
  } catch (const Error& e) {
    const std::string msg = e.what();
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << msg;
  }
}

TEST(CalibrationIoTest, RoundTrip) {
  const std::string dir = test::makeScratchDir("calib-io");
  const std::string path = dir + "/rig.yml";
  const Rig rig = makeRig();
  writeRig(path, rig);
  const Rig back = readRig(path);
  ASSERT_EQ(back.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_LT((back.cameras[i].K - rig.cameras[i].K).norm(), 1e-12);
    EXPECT_LT((back.cameras[i].D - rig.cameras[i].D).norm(), 1e-12);
    EXPECT_EQ(back.cameras[i].width, rig.cameras[i].width);
    EXPECT_EQ(back.cameras[i].height, rig.cameras[i].height);
    EXPECT_LT((back.poses[i].R - rig.poses[i].R).norm(), 1e-12);
    EXPECT_LT((back.poses[i].t - rig.poses[i].t).norm(), 1e-12);
    EXPECT_DOUBLE_EQ(back.camera_rms[i], rig.camera_rms[i]);
  }
  EXPECT_DOUBLE_EQ(back.rms, 0.25);
  // No temporary files are left beside the output.
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) (void)e, ++files;
  EXPECT_EQ(files, 1u);
}

TEST(CalibrationIoTest, ReadableByPlainOpenCv) {
  const std::string path = test::makeScratchDir("calib-io") + "/rig.yml";
  writeRig(path, makeRig());
  cv::FileStorage fs(path, cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat K1, D1, K2, D2, R2, T2;
  fs["K1"] >> K1;
  fs["D1"] >> D1;
  fs["K2"] >> K2;
  fs["D2"] >> D2;
  fs["R2"] >> R2;
  fs["T2"] >> T2;
  EXPECT_EQ(K1.size(), cv::Size(3, 3));
  EXPECT_EQ(D1.total(), 5u);
  EXPECT_DOUBLE_EQ(K2.at<double>(0, 0), 790.0);
  EXPECT_EQ(R2.size(), cv::Size(3, 3));
  EXPECT_EQ(T2.total(), 3u);
  EXPECT_DOUBLE_EQ(T2.at<double>(0), -120.5);
  EXPECT_EQ(static_cast<int>(fs["num_cameras"]), 2);
  std::vector<int> size;
  fs["image_size2"] >> size;
  EXPECT_EQ(size, (std::vector<int>{1024, 768}));
}

TEST(CalibrationIoTest, MissingFileNamesTheFile) {
  expectReadError("/nonexistent/dir/rig.yml", {"/nonexistent/dir/rig.yml", "not found"});
}

TEST(CalibrationIoTest, UnparsableFileNamesTheFile) {
  const std::string dir = test::makeScratchDir("calib-io");
  expectReadError(writeText(dir, "bad.yml", "%YAML:1.0\nK1: [ 1, 2\n  : :\n"), {"bad.yml"});
  expectReadError(writeText(dir, "empty.yml", ""), {"empty.yml"});
}

// Found by tests/fuzz/fuzz_calib_yaml (docs/fuzzing.md): OpenCV allocated rows x cols from the
// header before reading the data, so a mangled or huge "rows:" asked for gigabytes.
TEST(CalibrationIoTest, MatrixHeaderDisagreeingWithItsDataIsRefused) {
  const std::string dir = test::makeScratchDir("calib-io");
  const std::string head = "%YAML:1.0\n---\nnum_cameras: 1\nimage_size: [ 640, 480 ]\n";
  auto matrix = [](const std::string& rows, const std::string& cols, const std::string& data) {
    return "K1: !!opencv-matrix\n   rows: " + rows + "\n   cols: " + cols +
           "\n   dt: d\n   data: [ " + data + " ]\n";
  };
  expectReadError(writeText(dir, "mangled.yml", head + matrix("=", "1", "1., 2., 3.")),
                  {"mangled.yml", "K1", "disagree"});
  expectReadError(
      writeText(dir, "huge.yml", head + matrix("2000000000", "2000000000", "1., 2., 3.")),
      {"huge.yml", "K1", "disagree"});
  expectReadError(writeText(dir, "short.yml", head + matrix("3", "3", "1., 0., 320.")),
                  {"short.yml", "K1", "disagree"});
}

// Found by tests/fuzz/fuzz_calib_yaml: OpenCV's YAML parser throws std::length_error (not
// cv::Exception) on an empty key inside a map; it must reach the caller as an Error.
TEST(CalibrationIoTest, EmptyKeyInsideAMatrixIsAnError) {
  const std::string dir = test::makeScratchDir("calib-io");
  expectReadError(
      writeText(dir, "emptykey.yml", "%YAML:1.0\n---\nD1: !!opencv-matrix\n   rows: 1\n   : d\n"),
      {"emptykey.yml", "not a valid OpenCV YAML/XML file"});
}

// Found by tests/fuzz/fuzz_calib_yaml: NUL bytes after an XML declaration crash OpenCV 4.6's XML
// parser (SEGV); the reader refuses them first.
TEST(CalibrationIoTest, NulBytesAreRefusedBeforeOpenCvParses) {
  const std::string dir = test::makeScratchDir("calib-io");
  expectReadError(
      writeText(dir, "nul.xml", "<?xml version=" + std::string(50, '\0') + "v_storage>\n"),
      {"nul.xml", "NUL bytes"});
}

// Found by tests/fuzz/fuzz_calib_yaml (tests/fuzz/crashes/calib_yaml/timeout-2342...): OpenCV
// 4.6's YAML parser loops forever when a first document closed by indentation or by "..." is
// followed by a '-' that does not start "---". The reader refuses such files before parsing; if
// the check regressed, these cases would hang until the ctest timeout.
TEST(CalibrationIoTest, YamlThatHangsOpenCvIsRefusedBeforeParsing) {
  const std::string dir = test::makeScratchDir("calib-io");
  const std::string fuzzed =
      "%YAML:1.-matr\xe2x\n   ol: 3\n :1.-matr\xe2x\n   ol: 3\n   :5  :5.75eM\x01";
  expectReadError(writeText(dir, "fuzzed.yml", fuzzed), {"fuzzed.yml", "column 0", "line 2"});
  expectReadError(writeText(dir, "indented.yml", "%YAML:1.0\n a: 1\nxy\n-\n"),
                  {"indented.yml", "column 0"});
  expectReadError(writeText(dir, "twodocs.yml", "%YAML:1.0\na: 1\n...\n-\n"),
                  {"twodocs.yml", "more than one YAML document", "line 3"});
  expectReadError(writeText(dir, "inline.yml", "%YAML:1.0\n--- a: 1\nxy\n-\n"),
                  {"inline.yml", "'---' line"});
}

// A .gz calibration (OpenCV reads and writes them) is gunzipped and checked like a plain one:
// before, OpenCV decompressed it unchecked, so a gzipped hanging file hung the reader.
TEST(CalibrationIoTest, GzippedFileIsReadAndCheckedLikeAPlainOne) {
  const std::string dir = test::makeScratchDir("calib-io");
  const Rig rig = makeRig();
  writeRig(dir + "/rig.yml.gz", rig);
  std::ifstream in(dir + "/rig.yml.gz", std::ios::binary);
  const std::string packed((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(packed.size(), 2u);
  EXPECT_EQ(packed.substr(0, 2), "\x1f\x8b");  // gzip data, not plain text under a .gz name
  const Rig back = readRig(dir + "/rig.yml.gz");
  ASSERT_EQ(back.cameras.size(), rig.cameras.size());
  EXPECT_NEAR((back.cameras[1].K - rig.cameras[1].K).norm(), 0.0, 1e-9);
  // Plain OpenCV reads it too.
  cv::FileStorage opencv(dir + "/rig.yml.gz", cv::FileStorage::READ);
  ASSERT_TRUE(opencv.isOpened());
  EXPECT_EQ(static_cast<int>(opencv["num_cameras"]), static_cast<int>(rig.cameras.size()));
  cv::Mat K2;
  opencv["K2"] >> K2;
  EXPECT_NEAR(K2.at<double>(0, 0), rig.cameras[1].K(0, 0), 1e-9);

  expectReadError(writeText(dir, "hang.yml.gz", gzipText("%YAML:1.0\na: 1\n...\n-\n")),
                  {"hang.yml.gz", "more than one YAML document"});
  expectReadError(writeText(dir, "cut.yml.gz", packed.substr(0, packed.size() / 2)),
                  {"cut.yml.gz", "truncated gzip data"});
  std::string corrupt = packed;
  for (size_t i = 20; i < 40 && i < corrupt.size(); ++i)
    corrupt[i] = static_cast<char>(~corrupt[i]);
  expectReadError(writeText(dir, "corrupt.yml.gz", corrupt), {"corrupt.yml.gz", "gzip"});
  // 65 MB of spaces packed into about 64 kB: refused while decompressing, not held in memory.
  expectReadError(writeText(dir, "bomb.yml.gz", gzipText(std::string(65u << 20, ' '))),
                  {"bomb.yml.gz", "decompresses to more than 64 MB"});
  std::filesystem::remove_all(dir);
}

// The structure check refuses only what OpenCV itself never writes: comments, blank lines, CRLF
// line ends and a leading "---" are still read.
TEST(CalibrationIoTest, YamlCheckKeepsOrdinaryFiles) {
  const std::string dir = test::makeScratchDir("calib-io");
  const std::string path = dir + "/rig.yml";
  const Rig rig = makeRig();
  writeRig(path, rig);
  std::ifstream in(path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(text.rfind("%YAML", 0), 0u);
  std::string edited;
  for (char c : text) edited += (c == '\n') ? std::string("\r\n") : std::string(1, c);
  edited.insert(edited.find("\r\n") + 2, "# written by a test\r\n\r\n");
  const Rig back = readRig(writeText(dir, "edited.yml", edited));
  ASSERT_EQ(back.cameras.size(), rig.cameras.size());
  EXPECT_NEAR((back.cameras[1].K - rig.cameras[1].K).norm(), 0.0, 1e-9);
}

TEST(CalibrationIoTest, MissingKeyNamesFileAndKey) {
  const std::string dir = test::makeScratchDir("calib-io");
  const std::string path = dir + "/rig.yml";
  writeRig(path, makeRig());
  // Copy every key but T2.
  {
    cv::FileStorage in(path, cv::FileStorage::READ);
    cv::FileStorage out(dir + "/no_t2.yml", cv::FileStorage::WRITE);
    for (const auto& name : in.root().keys()) {
      if (name == "T2") continue;
      cv::FileNode n = in[name];
      if (n.isMap()) {
        cv::Mat m;
        n >> m;
        out << name << m;
      } else if (n.isSeq()) {
        std::vector<double> v;
        n >> v;
        out << name << v;
      } else {
        out << name << static_cast<double>(n);
      }
    }
  }
  expectReadError(dir + "/no_t2.yml", {"no_t2.yml", "'T2'"});
}

TEST(CalibrationIoTest, InvalidMatricesAreRefused) {
  const std::string dir = test::makeScratchDir("calib-io");
  auto withK = [&](const std::string& name, const cv::Mat& K) {
    const std::string path = dir + "/" + name;
    Rig rig = makeRig();
    writeRig(path, rig);
    cv::FileStorage in(path, cv::FileStorage::READ);
    cv::FileStorage out(path + ".yml", cv::FileStorage::WRITE);
    for (const auto& key : in.root().keys()) {
      cv::FileNode n = in[key];
      if (key == "K2") {
        out << key << K;
      } else if (n.isMap()) {
        cv::Mat m;
        n >> m;
        out << key << m;
      } else if (n.isSeq()) {
        std::vector<double> v;
        n >> v;
        out << key << v;
      } else {
        out << key << static_cast<double>(n);
      }
    }
    return path + ".yml";
  };
  cv::Mat singular = (cv::Mat_<double>(3, 3) << 0, 0, 320, 0, 0, 240, 0, 0, 1);
  expectReadError(withK("singular", singular), {"singular.yml", "K2"});
  cv::Mat negative = (cv::Mat_<double>(3, 3) << -800, 0, 320, 0, 800, 240, 0, 0, 1);
  expectReadError(withK("negative", negative), {"negative.yml", "K2"});
  cv::Mat wrong_shape = cv::Mat::eye(2, 3, CV_64F);
  expectReadError(withK("shape", wrong_shape), {"shape.yml", "K2", "2x3"});
  cv::Mat nan = (cv::Mat_<double>(3, 3) << 800, 0, std::nan(""), 0, 800, 240, 0, 0, 1);
  expectReadError(withK("nan", nan), {"nan.yml", "K2", "non-finite"});
}

TEST(CalibrationIoTest, ReadsOpenCvSampleIntrinsics) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  const std::string path = test::sharedData("stereo-chessboard/intrinsics.yml");
  Camera c1 = readCameraIntrinsics(path, 1);
  Camera c2 = readCameraIntrinsics(path, 2);
  EXPECT_NEAR(c1.K(0, 0), 534.8, 0.1);
  EXPECT_NEAR(c2.K(0, 2), 334.56, 0.1);
  EXPECT_EQ(c1.D.size(), 5);
  EXPECT_EQ(c1.width, 0);  // the sample file has no image size
  try {
    readCameraIntrinsics(path, 3);
    FAIL() << "camera 3 does not exist";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("K3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("intrinsics.yml"), std::string::npos) << e.what();
  }
  // readRig needs R/T: the sample is intrinsics only.
  expectReadError(path, {"intrinsics.yml"});
}

TEST(CalibrationIoTest, WriteIsAtomicAndRefusesMissingFolder) {
  EXPECT_THROW(writeRig("/nonexistent/dir/rig.yml", makeRig()), Error);
  const std::string dir = test::makeScratchDir("calib-io");
  Rig bad = makeRig();
  bad.poses.pop_back();
  EXPECT_THROW(writeRig(dir + "/rig.yml", bad), Error);
  EXPECT_FALSE(std::filesystem::exists(dir + "/rig.yml"));
}

}  // namespace
}  // namespace aam25d
