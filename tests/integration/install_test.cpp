// The installed library as a downstream project sees it: `cmake --install` of this build into a
// scratch prefix (no root needed), then tests/install_consumer configured with find_package(aam25d)
// against that prefix, built, and run on a render of a model's own instance; its fit must land on
// the true landmarks.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <regex>

#include "common/model_file.h"
#include "datasets/landmark_io.h"
#include "datasets/model_render.h"
#include "datasets/synthetic_render.h"
#include "test_data.h"

namespace aam25d {
namespace {

using test::shellQuoted;

namespace fs = std::filesystem;
using test::runCommand;
using test::toolPath;

// A small real model through the tools, as the fitter tests' fixture builds it (about 20 s).
std::string buildModel(const std::string& dir) {
  std::string out;
  const std::string model = dir + "/face.aam25d";
  EXPECT_EQ(runCommand(shellQuoted(toolPath("aam25d-synth")) + " -o " + shellQuoted(dir + "/cap") +
                           " --faces 20 --cameras 2 --noise 0.3 --seed 5 --no-board-images",
                       &out),
            0)
      << out;
  EXPECT_EQ(runCommand(shellQuoted(toolPath("aam25d-build")) + " --stereo " +
                           shellQuoted(dir + "/cap/faces/cam1") + " " +
                           shellQuoted(dir + "/cap/faces/cam2") + " --calib " +
                           shellQuoted(dir + "/cap/rig_truth.yml") + " -o " + shellQuoted(model) +
                           // One level and a given prior weight: the model is fitted once, and
                           // choosing the weight by held-out fits would be most of this build.
                           " --levels none --prior 1000",
                       &out),
            0)
      << out;
  return model;
}

TEST(Install, ConsumerFindsThePackageBuildsAndFits) {
  // The sanitizer run (quick mode, an instrumented build): the package's layout and its use by
  // a consumer are the Release run's to check; instrumented, the consumer's compile is most of
  // two minutes, and its fit runs the library code the fitter tests run instrumented.
  if (test::quickMode() && std::string(AAM25D_CONSUMER_FLAGS).find("sanitize") != std::string::npos)
    GTEST_SKIP() << "sanitizer run: the install is checked in the Release run";
  const std::string dir = test::makeScratchDir("install");
  const std::string prefix = dir + "/prefix";
  const std::string cmake = shellQuoted(AAM25D_CMAKE_COMMAND);
  std::string out;

  // 1. Install (DESTDIR would redirect it, so it is cleared).
  ASSERT_EQ(runCommand("env -u DESTDIR " + cmake + " --install " + shellQuoted(AAM25D_BUILD_DIR) +
                           " --prefix " + shellQuoted(prefix),
                       &out),
            0)
      << out;
  const std::string include_dir = prefix + "/" + AAM25D_INSTALL_INCLUDEDIR;
  const std::string cmake_dir = prefix + "/" + AAM25D_INSTALL_CMAKEDIR;
  for (const std::string& file :
       {include_dir + "/fitter/fitter.h", include_dir + "/fitter/initial_estimate.h",
        include_dir + "/fitter/haar_face_detector.h", include_dir + "/common/face_detector.h",
        include_dir + "/fitter/tracker.h", include_dir + "/common/version.h",
        cmake_dir + "/aam25dConfig.cmake", cmake_dir + "/aam25dConfigVersion.cmake",
        cmake_dir + "/aam25dTargets.cmake"})
    EXPECT_TRUE(fs::exists(file)) << file << " not installed:\n" << out;
  // Internal headers stay out of the package: the installed API is the small, stable one.
  for (const char* internal : {"fitter/internal/fit_model.h", "fitter/internal/normal_equations.h",
                               "fitter/internal/pose.h", "fitter/internal/fit_driver.h",
                               "common/cli.h", "common/progress.h", "common/atomic_file.h"})
    EXPECT_FALSE(fs::exists(include_dir + "/" + internal)) << internal << " is installed";

  // The boundary holds: an installed header includes only installed headers of the project
  // (an include of an internal one would compile here and break every consumer).
  const std::regex project_include("#include \"((common|fitter|calib|builder|datasets)/[^\"]+)\"");
  int installed_headers = 0;
  for (const auto& e : fs::recursive_directory_iterator(include_dir)) {
    if (e.path().extension() != ".h") continue;
    ++installed_headers;
    std::ifstream header(e.path());
    const std::string text((std::istreambuf_iterator<char>(header)),
                           std::istreambuf_iterator<char>());
    for (std::sregex_iterator it(text.begin(), text.end(), project_include), end; it != end; ++it)
      EXPECT_TRUE(fs::exists(include_dir + "/" + (*it)[1].str()))
          << e.path() << " includes " << (*it)[1] << ", which is not installed";
  }
  EXPECT_GE(installed_headers, 20);

  // 2. Configure and build the consumer against the prefix only.
  const std::string build = dir + "/consumer-build";
  ASSERT_EQ(
      runCommand(
          cmake + " -S " + shellQuoted(std::string(AAM25D_SOURCE_DIR) + "/tests/install_consumer") +
              " -B " + shellQuoted(build) + " -G " + shellQuoted(AAM25D_CMAKE_GENERATOR) +
              " -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=" +
              shellQuoted(AAM25D_CXX_COMPILER) + " -DCMAKE_PREFIX_PATH=" + shellQuoted(prefix) +
              " -DCMAKE_CXX_FLAGS=" + shellQuoted(AAM25D_CONSUMER_FLAGS) +
              " -DCMAKE_EXE_LINKER_FLAGS=" + shellQuoted(AAM25D_CONSUMER_FLAGS),
          &out),
      0)
      << out;
  // find_package must have found this prefix's package, not another installed copy.
  std::ifstream cache(build + "/CMakeCache.txt");
  const std::string cache_text((std::istreambuf_iterator<char>(cache)),
                               std::istreambuf_iterator<char>());
  EXPECT_NE(cache_text.find("aam25d_DIR:PATH=" + cmake_dir), std::string::npos) << cache_text;
  ASSERT_EQ(runCommand(cmake + " --build " + shellQuoted(build), &out), 0) << out;
  const std::string consumer = build + "/aam25d-consumer";
  ASSERT_TRUE(fs::exists(consumer)) << out;

  // 3. A render of a known instance of a small model, its true landmarks, and a start from
  //    those landmarks with 1 px of noise (the consumer places the mean shape on them by PnP).
  const std::string model_path = buildModel(dir);
  ASSERT_FALSE(HasFailure());
  const Model model = loadModel(model_path);
  std::mt19937 rng(23);
  std::normal_distribution<double> g(0, 1);
  ModelInstance truth;
  truth.p.resize(model.pdm.modeCount());
  for (int i = 0; i < truth.p.size(); ++i)
    truth.p[i] = 0.5 * std::sqrt(model.pdm.variances[i]) * g(rng);
  truth.lambda = Eigen::VectorXd::Zero(model.appearance.modeCount() + 2);
  for (int i = 0; i < model.appearance.modeCount(); ++i)
    truth.lambda[i] = 0.5 * std::sqrt(model.appearance.variances[i]) * g(rng);
  truth.pose = model.base_pose *
               RigidTransform{Eigen::AngleAxisd(0.08, Eigen::Vector3d::UnitY()).toRotationMatrix(),
                              Eigen::Vector3d::Zero()};
  MeshRenderParams render;
  render.blur_sigma = 0.5;
  render.noise_sigma = 1.0;
  render.noise_seed = 3;
  const cv::Mat background =
      makeProceduralBackground(cv::Size(model.camera.width, model.camera.height), 3);
  ASSERT_TRUE(
      cv::imwrite(dir + "/face.png", renderModelInstance(model, truth, background, render)));
  Landmarks2D truth_2d{instanceLandmarks(model, truth), "ibug68", ""};
  writePts(dir + "/truth.pts", truth_2d);
  Landmarks2D start = truth_2d;
  for (Eigen::Vector2d& p : start.points) p += Eigen::Vector2d(g(rng), g(rng)) / std::sqrt(2.0);
  writePts(dir + "/start.pts", start);

  // 4. The consumer's fit.
  const int rc = runCommand(
      shellQuoted(consumer) + " " + shellQuoted(model_path) + " " + shellQuoted(dir + "/face.png") +
          " " + shellQuoted(dir + "/start.pts") + " " + shellQuoted(dir + "/truth.pts"),
      &out);
  std::printf("%s", out.c_str());
  EXPECT_EQ(rc, 0) << out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("RESULT status=converged .*rms_px=([0-9.]+)")))
      << out;
  EXPECT_LT(std::stod(m[1]), 1.5) << out;

  // 5. The installed automatic start (fitter/automatic_start.h), as aam25d-fit starts.
  const int rc_auto =
      runCommand(shellQuoted(consumer) + " " + shellQuoted(model_path) + " " +
                     shellQuoted(dir + "/face.png") + " auto " + shellQuoted(dir + "/truth.pts"),
                 &out);
  std::printf("%s", out.c_str());
  EXPECT_EQ(rc_auto, 0) << out;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("RESULT status=converged .*rms_px=([0-9.]+)")))
      << out;
  EXPECT_LT(std::stod(m[1]), 1.5) << out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aam25d
