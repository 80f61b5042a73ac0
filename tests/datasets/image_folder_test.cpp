#include "datasets/image_folder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "common/error.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

void touch(const std::string& path) { std::ofstream(path) << "x"; }

std::vector<std::string> names(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const std::string& p : paths) out.push_back(fs::path(p).filename().string());
  return out;
}

std::string errorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(FrameKey, TrailingNumberWithoutLeadingZeros) {
  EXPECT_EQ(frameKey("/a/b/Calibratie 1_L_137.jpg"), "137");
  EXPECT_EQ(frameKey("left01.jpg"), "1");
  EXPECT_EQ(frameKey("subject1_Middle_1816.JPG"), "1816");
  EXPECT_EQ(frameKey("frame_000.png"), "0");
  EXPECT_EQ(frameKey("/x/frontal.jpg"), "frontal");
  EXPECT_EQ(frameKey("dir with space/Kamera ü 7.tif"), "7");
  EXPECT_EQ(frameKey("01-1m.jpg"), "01-1m");
}

TEST(ListImages, NaturalOrderAnyCaseSpacesAndUnicode) {
  const std::string dir = test::makeScratchDir("imgs");
  for (const char* n : {"cam 10.jpg", "cam 2.JPG", "cam 1.png", "Bild ü 3.tiff", "notes.txt",
                        ".hidden 4.jpg", "cam 02b.bmp"}) {
    touch(dir + "/" + n);
  }
  fs::create_directory(dir + "/sub.jpg");  // a folder with an image-like name is no image
  std::vector<std::string> got = names(listImages(dir));
  std::vector<std::string> want = {"Bild ü 3.tiff", "cam 1.png", "cam 2.JPG", "cam 02b.bmp",
                                   "cam 10.jpg"};
  EXPECT_EQ(got, want);
}

TEST(ListImages, ErrorsNameTheFolder) {
  const std::string dir = test::makeScratchDir("noimgs");
  touch(dir + "/readme.txt");
  std::string e = errorOf([&] { listImages(dir); });
  EXPECT_NE(e.find(dir), std::string::npos) << e;
  EXPECT_NE(e.find("no images"), std::string::npos) << e;
  e = errorOf([&] { listImages(dir + "/absent"); });
  EXPECT_NE(e.find("absent"), std::string::npos) << e;
  EXPECT_NE(e.find("not found"), std::string::npos) << e;
  e = errorOf([&] { listImages(dir + "/readme.txt"); });
  EXPECT_NE(e.find("not an image folder"), std::string::npos) << e;
}

TEST(ListImages, RealUtwenteFolderInFrameOrder) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  std::vector<std::string> got = names(listImages(test::sharedData("utwente-3cam/subject1/left")));
  std::vector<std::string> want = {"subject1_Left_1.jpg", "subject1_Left_365.jpg",
                                   "subject1_Left_729.jpg", "subject1_Left_1093.jpg",
                                   "subject1_Left_1457.jpg"};
  EXPECT_EQ(got, want);
  // Calibration folder names contain spaces.
  EXPECT_EQ(listImages(test::sharedData("utwente-3cam/calibration1/left")).size(), 20u);
}

TEST(PairFrames, StrictRejectsMismatchedRealFrames) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  const std::string left = test::sharedData("utwente-3cam/subject1/left");
  const std::string middle = test::sharedData("utwente-3cam/subject1/middle");
  std::string e = errorOf([&] { pairFrames({left, middle}, false, nullptr); });
  ASSERT_FALSE(e.empty());
  EXPECT_NE(e.find(left), std::string::npos) << e;
  EXPECT_NE(e.find("subject1_Left_365.jpg"), std::string::npos) << e;
  EXPECT_NE(e.find("subject1_Middle_364.jpg"), std::string::npos) << e;
}

TEST(PairFrames, PartialKeepsSharedFrameAndWarnsByName) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  const std::string left = test::sharedData("utwente-3cam/subject1/left");
  const std::string middle = test::sharedData("utwente-3cam/subject1/middle");
  std::vector<std::string> warnings;
  std::vector<FrameGroup> groups = pairFrames({left, middle}, true, &warnings);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0].key, "1");
  EXPECT_EQ(fs::path(groups[0].images[0]).filename(), "subject1_Left_1.jpg");
  EXPECT_EQ(fs::path(groups[0].images[1]).filename(), "subject1_Middle_1.jpg");
  EXPECT_EQ(warnings.size(), 4u + 5u);  // 4 left and 5 middle frames without a partner
  bool named = false;
  for (const std::string& w : warnings) named |= w.find("subject1_Middle_1816.jpg") != w.npos;
  EXPECT_TRUE(named);

  // Three cameras: left and right agree, so their frames are kept with the middle view empty.
  const std::string right = test::sharedData("utwente-3cam/subject1/right");
  groups = pairFrames({left, middle, right}, true, &warnings);
  ASSERT_EQ(groups.size(), 5u);
  EXPECT_EQ(groups[0].key, "1");
  EXPECT_EQ(groups[1].key, "365");
  EXPECT_EQ(groups[4].key, "1457");
  EXPECT_EQ(groups[1].images[1], "");
  EXPECT_FALSE(groups[1].images[2].empty());
}

TEST(PairFrames, StrictPairsMatchingRealFolders) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  std::vector<FrameGroup> groups =
      pairFrames({test::sharedData("utwente-3cam/calibration1/left"),
                  test::sharedData("utwente-3cam/calibration1/right")},
                 false, nullptr);
  ASSERT_EQ(groups.size(), 20u);
  EXPECT_EQ(groups[0].key, "1");
  EXPECT_EQ(groups[1].key, "137");
  EXPECT_EQ(fs::path(groups[1].images[1]).filename(), "Calibratie 1_R_137.jpg");
}

TEST(PairFrames, DuplicateKeyInOneFolderIsAnError) {
  const std::string a = test::makeScratchDir("pairA");
  const std::string b = test::makeScratchDir("pairB");
  touch(a + "/left01.jpg");
  touch(a + "/left1.png");
  touch(b + "/right01.jpg");
  std::string e = errorOf([&] { pairFrames({a, b}, true, nullptr); });
  EXPECT_NE(e.find(a), std::string::npos) << e;
  EXPECT_NE(e.find("left1.png"), std::string::npos) << e;
}

TEST(PairFrames, MissingFolderIsNamed) {
  const std::string a = test::makeScratchDir("pairC");
  touch(a + "/x1.jpg");
  std::string e = errorOf([&] { pairFrames({a, a + "/gone"}, false, nullptr); });
  EXPECT_NE(e.find(a + "/gone"), std::string::npos) << e;
}

}  // namespace
}  // namespace aam25d
