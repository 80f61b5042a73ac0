#include "datasets/landmark_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Runs `fn`, expects an aam25d::Error whose message names `path` and contains `part`.
template <typename Fn>
void expectError(Fn fn, const std::string& path, const std::string& part) {
  try {
    fn();
    ADD_FAILURE() << "no error for " << path;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(part), std::string::npos) << what;
  }
}

Landmarks2D sample(size_t n) {
  Landmarks2D lm;
  for (size_t i = 0; i < n; ++i) lm.points.emplace_back(10.25 + i * 3.5, 400.125 - i * 1.0 / 3);
  lm.scheme = schemeForCount(n);
  return lm;
}

TEST(LandmarkIo, ReadsEveryImmDatFile) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  size_t files = 0;
  for (const auto& entry : fs::directory_iterator(test::sharedData("imm"))) {
    if (entry.path().extension() != ".dat") continue;
    const std::string path = entry.path().string();
    Landmarks2D lm = readLandmarks(path, 58);
    ASSERT_EQ(lm.size(), 58u) << path;
    EXPECT_EQ(lm.scheme, "imm58");
    EXPECT_EQ(lm.source, path);
    for (const Eigen::Vector2d& p : lm.points) {
      EXPECT_GE(p.x(), 0) << path;
      EXPECT_LT(p.x(), 640) << path;
      EXPECT_GE(p.y(), 0) << path;
      EXPECT_LT(p.y(), 480) << path;
    }
    ++files;
  }
  EXPECT_EQ(files, 180u);
}

TEST(LandmarkIo, FindsImmLandmarksBesideImage) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  auto found = findLandmarkFile(test::sharedData("imm/01-1m.jpg"));
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(fs::path(*found).filename(), "01-1m.dat");
  EXPECT_FALSE(findLandmarkFile(test::sharedData("stereo-chessboard/left01.jpg")).has_value());
}

TEST(LandmarkIo, FindsLandmarksInSeparateFolder) {
  const std::string dir = test::makeScratchDir("lmfind");
  writePts(dir + "/face 1.pts", sample(3));
  auto found = findLandmarkFile("/nowhere/face 1.jpg", dir);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(*found, dir + "/face 1.pts");
  EXPECT_FALSE(findLandmarkFile("/nowhere/face 2.jpg", dir).has_value());
}

TEST(LandmarkIo, PtsRoundTripIsOneBasedOnDisk) {
  const std::string dir = test::makeScratchDir("lmpts");
  const std::string path = dir + "/a.pts";
  Landmarks2D lm = sample(68);
  writePts(path, lm);
  Landmarks2D back = readLandmarks(path, 68);
  EXPECT_EQ(back.scheme, "ibug68");
  for (size_t i = 0; i < lm.size(); ++i) {
    EXPECT_NEAR(back.points[i].x(), lm.points[i].x(), 1e-8);
    EXPECT_NEAR(back.points[i].y(), lm.points[i].y(), 1e-8);
  }
  // iBUG's files count pixels from 1; the first point is stored shifted by one.
  std::ifstream in(path);
  std::string version, n_points, brace;
  double x, y;
  std::getline(in, version);
  std::getline(in, n_points);
  std::getline(in, brace);
  in >> x >> y;
  EXPECT_EQ(version, "version: 1");
  EXPECT_EQ(n_points, "n_points: 68");
  EXPECT_EQ(brace, "{");
  EXPECT_DOUBLE_EQ(x, 11.25);
}

TEST(LandmarkIo, ReadsIbugStylePts) {
  const std::string dir = test::makeScratchDir("lmibug");
  const std::string path = dir + "/img.pts";
  writeText(path, "version: 1\r\nn_points:  3\r\n{\r\n1 1\r\n2.5 3.5\r\n100 200\r\n}\r\n");
  Landmarks2D lm = readLandmarks(path);
  ASSERT_EQ(lm.size(), 3u);
  EXPECT_DOUBLE_EQ(lm.points[0].x(), 0.0);
  EXPECT_DOUBLE_EQ(lm.points[1].y(), 2.5);
  EXPECT_EQ(lm.scheme, "custom3");
}

TEST(LandmarkIo, JsonRoundTripKeepsScheme) {
  const std::string dir = test::makeScratchDir("lmjson");
  const std::string path = dir + "/b.json";
  Landmarks2D lm = sample(5);
  lm.scheme = "my5";
  writeLandmarksJson(path, lm);
  Landmarks2D back = readLandmarks(path, 5);
  EXPECT_EQ(back.scheme, "my5");
  for (size_t i = 0; i < lm.size(); ++i) EXPECT_EQ(back.points[i], lm.points[i]);
}

TEST(LandmarkIo, WritersRefuseNonFinitePoints) {
  const std::string dir = test::makeScratchDir("lmnan");
  Landmarks2D lm = sample(4);
  lm.points[2].x() = std::numeric_limits<double>::quiet_NaN();
  expectError([&] { writePts(dir + "/n.pts", lm); }, "n.pts", "not finite");
  expectError([&] { writeLandmarksJson(dir + "/n.json", lm); }, "n.json", "not finite");
  EXPECT_FALSE(fs::exists(dir + "/n.pts"));
}

TEST(LandmarkIo, ReadsAsfWithRelativeCoordinates) {
  const std::string dir = test::makeScratchDir("lmasf");
  const std::string asf =
      "######\n# AAM Shape File\n######\n\n#\n# number of model points\n#\n3\n\n"
      "#\n# model points\n#\n"
      "0 0 0.5 0.25 0 2 1\n0 0 0.25 0.5 1 0 2\n0 0 1.0 1.0 2 1 0\n\n"
      "#\n# host image\n#\nhost.png\n";
  writeText(dir + "/face.asf", asf);
  // Given the size.
  Landmarks2D lm = readAsf(dir + "/face.asf", cv::Size(640, 480));
  ASSERT_EQ(lm.size(), 3u);
  EXPECT_DOUBLE_EQ(lm.points[0].x(), 320);
  EXPECT_DOUBLE_EQ(lm.points[0].y(), 120);
  // No image yet: the error says what is missing.
  expectError([&] { readLandmarks(dir + "/face.asf"); }, "face.asf", "no readable image");
  // The host image named in the file gives the size.
  cv::imwrite(dir + "/host.png", cv::Mat(100, 200, CV_8UC1, cv::Scalar(0)));
  lm = readLandmarks(dir + "/face.asf", 3);
  EXPECT_DOUBLE_EQ(lm.points[2].x(), 200);
  EXPECT_DOUBLE_EQ(lm.points[2].y(), 100);
  // Pixel coordinates in an .asf are refused, naming the line.
  writeText(dir + "/pix.asf", "2\n0 0 230 120 0 1 1\n0 0 0.5 0.5 1 0 0\n");
  expectError([&] { readAsf(dir + "/pix.asf", cv::Size(640, 480)); }, "pix.asf", "line 2");
  // Fewer points than announced.
  writeText(dir + "/short.asf", "3\n0 0 0.1 0.1 0 1 1\n0 0 0.5 0.5 1 0 0\n");
  expectError([&] { readAsf(dir + "/short.asf", cv::Size(640, 480)); }, "short.asf", "3");
}

TEST(LandmarkIo, BadInputErrorsNameTheFile) {
  const std::string dir = test::makeScratchDir("lmbad");
  auto check = [&](const std::string& name, const std::string& text, const std::string& part) {
    writeText(dir + "/" + name, text);
    expectError([&] { readLandmarks(dir + "/" + name); }, name, part);
  };
  check("garbage.dat", "1 10 20\n2 abc 30\n", "line 2");
  check("garbage2.dat", "1 10 20\n2 12abc 30\n", "'12abc'");
  check("nan.dat", "1 10 20\n2 nan 30\n", "not a finite number");
  check("inf.pts", "version: 1\nn_points: 2\n{\n1 2\ninf 3\n}\n", "line 5");
  check("negative.dat", "-1 10 20\n", "not positive");
  check("duplicate.dat", "1 10 20\n2 11 21\n2 12 22\n", "duplicate index 2");
  check("gap.dat", "1 10 20\n3 11 21\n", "where 2 was expected");
  check("columns.dat", "1 10 20 5\n", "expected 'index x y'");
  check("count.pts", "version: 1\nn_points: 3\n{\n1 2\n3 4\n}\n", "n_points: 3");
  check("noclose.pts", "version: 1\nn_points: 1\n{\n1 2\n", "missing '}'");
  check("noheader.pts", "1 2\n3 4\n", "line 1");
  check("empty.dat", "", "no points");
  check("bad.json", "{\"points\": [[1, 2], [3]]}", "points[1]");
  check("broken.json", "{\"points\": [[1, 2]", "not valid JSON");
  check("unknown.txt", "1 2\n", "unknown landmark file extension");

  expectError([&] { readLandmarks(dir + "/missing.pts"); }, "missing.pts", "not found");
  writeText(dir + "/ok.pts", "version: 1\nn_points: 2\n{\n1 2\n3 4\n}\n");
  expectError([&] { readLandmarks(dir + "/ok.pts", 68); }, "ok.pts", "expected 68");
}

TEST(LandmarkIo, WrongCountOnRealImmFile) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  const std::string path = test::sharedData("imm/01-1m.dat");
  expectError([&] { readLandmarks(path, 68); }, "01-1m.dat", "holds 58 points, expected 68");
}

}  // namespace
}  // namespace aam25d
