// aam25d-inspect on good and bad model files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/model_file.h"
#include "small_model_fixture.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

class InspectTool : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::makeScratchDir("inspect");
    path_ = dir_ + "/m.aam25d";
    saveModel(test::smallShapeModel(), path_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  int inspect(const std::string& args, std::string* out) {
    return test::runCommand("'" + test::toolPath("aam25d-inspect") + "' " + args, out);
  }
  std::string dir_, path_;
};

TEST_F(InspectTool, JsonSummaryHasTheDocumentedKeys) {
  std::string out;
  ASSERT_EQ(inspect("--json '" + path_ + "'", &out), 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["format_version"], "1." + std::to_string(kModelFormatMinor));
  EXPECT_EQ(j["kind"], "2.5d");
  EXPECT_EQ(j["landmarks"], 3);
  EXPECT_EQ(j["shape_modes"], 1);
  EXPECT_EQ(j["triangles"], 1);
  EXPECT_EQ(j["mean_shape_mm"][1], nlohmann::json({30.0, 0.0, 0.0}));
  EXPECT_EQ(j["camera"]["image_size"], nlohmann::json({640, 480}));
  EXPECT_EQ(j["base_pose"]["t"][2], 500.0);
}

TEST_F(InspectTool, PicturesOfAShapeModel) {
  std::string out;
  ASSERT_EQ(inspect("'" + path_ + "' --pictures '" + dir_ + "/pics'", &out), 0) << out;
  const cv::Mat modes = cv::imread(dir_ + "/pics/shape_modes.png");
  EXPECT_EQ(modes.cols, 3 * 240);  // -3 sd, mean, +3 sd
  EXPECT_EQ(modes.rows, 240);      // one mode
  std::ifstream obj(dir_ + "/pics/mean_shape.obj");
  int vertices = 0, faces = 0;
  for (std::string line; std::getline(obj, line);) {
    vertices += line.rfind("v ", 0) == 0;
    faces += line.rfind("f ", 0) == 0;
  }
  EXPECT_EQ(vertices, 3);
  EXPECT_EQ(faces, 1);
  EXPECT_TRUE(fs::exists(dir_ + "/pics/mean_shape.ply"));
  EXPECT_FALSE(fs::exists(dir_ + "/pics/mean_appearance.png"));  // shape-only model
}

// docs/model-format.md promises a reader with numpy and the standard library only.
TEST_F(InspectTool, PythonReaderFollowsTheDocumentedFormat) {
  std::string out;
  if (test::runCommand("/usr/bin/python3 -c 'import numpy'", &out) != 0)
    GTEST_SKIP() << "no numpy for /usr/bin/python3 (scripts/setup.sh installs python3-numpy)";
  ASSERT_EQ(test::runCommand("/usr/bin/python3 '" + std::string(AAM25D_SOURCE_DIR) +
                                 "/scripts/read_model.py' '" + path_ + "'",
                             &out),
            0)
      << out;
  EXPECT_NE(out.find("pdm.s0 (9,)"), std::string::npos) << out;
  EXPECT_NE(out.find("pdm.phi (9, 1)"), std::string::npos) << out;
  EXPECT_NE(out.find("mesh.triangles (1, 3)"), std::string::npos) << out;
  EXPECT_NE(out.find("'landmark_scheme': 'custom3'"), std::string::npos) << out;
}

TEST_F(InspectTool, TruncatedModelIsRefusedByName) {
  fs::resize_file(path_, fs::file_size(path_) - 10);
  std::string out;
  EXPECT_EQ(inspect("'" + path_ + "'", &out), 1);
  EXPECT_NE(out.find(path_), std::string::npos) << out;
  EXPECT_NE(out.find("truncated"), std::string::npos) << out;
}

TEST_F(InspectTool, NotAModelIsRefusedByName) {
  std::ofstream(dir_ + "/x.aam25d") << "hello, I am a text file";
  std::string out;
  EXPECT_EQ(inspect("'" + dir_ + "/x.aam25d'", &out), 1);
  EXPECT_NE(out.find("wrong magic"), std::string::npos) << out;
}

TEST_F(InspectTool, MissingFileAndUsage) {
  std::string out;
  EXPECT_EQ(inspect("'" + dir_ + "/none.aam25d'", &out), 1);
  EXPECT_NE(out.find("none.aam25d"), std::string::npos) << out;
  EXPECT_EQ(inspect("", &out), 2);
  EXPECT_EQ(inspect("--bogus", &out), 2);
}

}  // namespace
}  // namespace aam25d
