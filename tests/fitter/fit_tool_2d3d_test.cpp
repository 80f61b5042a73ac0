// The combined 2D+3D AAM through the tools: aam25d-build --2d --nrsfm / --pdm3d writes a 2D model
// carrying 3D shapes, aam25d-fit --algorithm po2d3d|sic2d3d fits it, and bad input is refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/model_file.h"
#include "fit_fixture.h"
#include "fit_tool_fixture.h"
#include "fitter/fitter.h"
#include "test_data.h"

namespace aam25d::test {
namespace {

namespace fs = std::filesystem;

std::string tool(const char* name) { return shellQuoted(toolPath(name)); }

// A copy of the first `count` annotated camera-1 training images of the fixture.
std::string trainingCopy(const std::string& dir, size_t count) {
  const std::string out = dir + "/train";
  fs::create_directories(out);
  const std::vector<std::string> images = fitFixtureCamera1Images();
  for (size_t i = 0; i < std::min(count, images.size()); ++i) {
    const fs::path image(images[i]);
    fs::copy_file(image, out + "/" + image.filename().string());
    fs::path pts = image;
    pts.replace_extension(".pts");
    fs::copy_file(pts, out + "/" + pts.filename().string());
  }
  return out;
}

TEST(FitTool2d3d, BuildsBothKindsOf3dShapesAndFitsThem) {
  const std::string dir = makeScratchDir("fit-2d3d");
  const std::string train = trainingCopy(dir, 100);
  std::string out;
  ASSERT_EQ(runCommand(tool("aam25d-build") + " --2d " + shellQuoted(train) + " --nrsfm -o " +
                           shellQuoted(dir + "/nrsfm.aam25d") + " --levels none",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("by NRSfM (EM-PPCA)"), std::string::npos) << out;
  const Model nrsfm = loadModel(dir + "/nrsfm.aam25d");
  EXPECT_EQ(nrsfm.shape3d_source, "em-ppca");
  EXPECT_EQ(nrsfm.shape3d.vertexCount(), nrsfm.vertexCount());
  EXPECT_GE(nrsfm.shape3d.modeCount(), 1);
  ASSERT_EQ(runCommand(tool("aam25d-build") + " --2d " + shellQuoted(train) + " --pdm3d " +
                           shellQuoted(fitFixtureModelPath()) + " -o " +
                           shellQuoted(dir + "/metric.aam25d") + " --levels none",
                       &out),
            0)
      << out;
  const Model metric = loadModel(dir + "/metric.aam25d");
  EXPECT_EQ(metric.shape3d_source, "metric");
  EXPECT_EQ((metric.shape3d.s0 - fitFixtureModel().pdm.s0).norm(), 0.0);

  // Fits of two training images (quick mode, the sanitizer run: one) from their landmark files;
  // the 2D shape must project the 3D.
  const int fitted = quickMode() ? 1 : 2;
  const std::string in = dir + "/in";
  fs::create_directories(in);
  const std::vector<std::string> images = fitFixtureCamera1Images();
  for (int i = 0; i < fitted; ++i)
    for (const char* ext : {".png", ".pts"}) {
      fs::path from(images[i]);
      from.replace_extension(ext);
      fs::copy_file(from, in + "/" + from.filename().string());
    }
  for (const char* model : {"nrsfm", "metric"}) {
    for (const char* algorithm : {"po2d3d", "sic2d3d"}) {
      const std::string fits = dir + "/" + model + "-" + algorithm;
      const ToolRun run = runFit(std::string(" --algorithm ") + algorithm + " --init landmarks " +
                                     shellQuoted(in) + " -o " + shellQuoted(fits),
                                 dir + "/" + model + ".aam25d");
      ASSERT_EQ(run.code, 0) << run.output;
      for (int i = 0; i < fitted; ++i) {
        const nlohmann::json j =
            readJson(fits + "/" + fs::path(images[i]).stem().string() + ".json");
        EXPECT_EQ(j["algorithm"], algorithm);
        ASSERT_TRUE(j.contains("shape3d")) << j.dump();
        EXPECT_EQ(j["shape3d"]["p"].size(),
                  static_cast<size_t>(model == std::string("nrsfm") ? nrsfm.shape3d.modeCount()
                                                                    : metric.shape3d.modeCount()));
        EXPECT_GT(j["shape3d"]["scale"].get<double>(), 0.0);
        // The x, y columns of the 3D shape in pixels are its projection.
        const Points projection = jsonPoints(j["shape3d"]["shape_px"]);
        ASSERT_EQ(projection.size(), j["landmarks"].size());
        const double rms = pointRms(projection, jsonPoints(j["landmarks"]));
        std::printf("%s %s %s: 2D shape %.3f px from its 3D projection, status %s\n", model,
                    algorithm, fs::path(images[i]).stem().c_str(), rms,
                    j["status"].get<std::string>().c_str());
        // NRSfM's shapes come from these 2D training shapes, so the 2D model can follow their
        // projections (measured 0.35-0.42 px); the metric PDM's projections lie partly outside
        // the 4 modes of this 20-image 2D model (3.7-4.1 px), where K = 10^4 settles between.
        EXPECT_LT(rms, model == std::string("nrsfm") ? 0.5 : 6.0);
      }
    }
  }
  fs::remove_all(dir);
}

TEST(FitTool2d3d, RefusesBadInput) {
  const std::string dir = makeScratchDir("fit-2d3d-bad");
  const std::string few = trainingCopy(dir, 6);
  const std::string model = shellQuoted(dir + "/m.aam25d");
  struct Case {
    std::string args;
    int rc;
    std::string message;
  };
  const std::vector<Case> cases = {
      // Refused before the appearance model is built.
      {"--2d " + shellQuoted(few) + " --nrsfm -o " + model, 1,
       "NRSfM of 4 modes (--nrsfm) needs at least 10 annotated images (found 6)"},
      {"--2d " + shellQuoted(few) + " --nrsfm torresani -o " + model, 2, "unknown method"},
      {"--2d " + shellQuoted(few) + " --nrsfm --pdm3d " + shellQuoted(fitFixtureModelPath()) +
           " -o " + model,
       2, "not both"},
      {"--multiview " + shellQuoted(few) + " --nrsfm -o " + model, 2, "need --2d"},
  };
  std::string out;
  for (const Case& c : cases) {
    EXPECT_EQ(runCommand(tool("aam25d-build") + " " + c.args, &out), c.rc) << c.args << "\n" << out;
    EXPECT_NE(out.find(c.message), std::string::npos) << c.args << "\n" << out;
    EXPECT_FALSE(fs::exists(dir + "/m.aam25d")) << c.args;
  }
  // A 2D model as --pdm3d; then a 2D+3D algorithm on a 2D model without 3D shapes.
  ASSERT_EQ(runCommand(tool("aam25d-build") + " --2d " + shellQuoted(few) + " --levels none -o " +
                           shellQuoted(dir + "/plain.aam25d"),
                       &out),
            0)
      << out;
  EXPECT_EQ(runCommand(tool("aam25d-build") + " --2d " + shellQuoted(few) + " --pdm3d " +
                           shellQuoted(dir + "/plain.aam25d") + " -o " + model,
                       &out),
            1)
      << out;
  EXPECT_NE(out.find("is a 2D model"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir + "/m.aam25d"));
  const ToolRun fit =
      runFit("--algorithm po2d3d " + shellQuoted(few) + " -o " + shellQuoted(dir + "/fits"),
             dir + "/plain.aam25d");
  EXPECT_TRUE(fit.code == 1 || fit.code == 2) << fit.code << "\n" << fit.output;
  EXPECT_NE(fit.output.find("--nrsfm"), std::string::npos) << fit.output;
  EXPECT_FALSE(fs::exists(dir + "/fits"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aam25d::test
