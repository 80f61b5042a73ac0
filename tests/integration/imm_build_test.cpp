// The IMM database through aam25d-build --multiview: a 58-point metric 3D PDM from the neutral
// views (1, 3, 4, 5) by bundle adjustment, every image fitted, and the appearance model; fits
// from dlib's start, also through calibration files of the model's camera.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/calibration_io.h"
#include "common/model_file.h"
#include "common/pdm.h"
#include "datasets/landmark_io.h"
#include "fitter/camera_rescale.h"
#include "test_data.h"

namespace aam25d {
namespace {

using test::shellQuoted;

namespace fs = std::filesystem;

TEST(ImmBuild, MultiviewModelFromMonocularViews) {
  const std::string data = test::sharedData("imm");
  if (!fs::is_directory(data)) GTEST_SKIP() << "no real data at " << data;
  const std::string dir = test::makeScratchDir("imm");
  // Quick mode (the sanitizer run): persons 01-12 only, a copy of their files; the same code
  // paths at 40 % of the instrumented time. The Release run builds all 30.
  const size_t persons = test::quickMode() ? 12 : 30;
  std::string images = data;
  if (test::quickMode()) {
    images = dir + "/persons";
    fs::create_directories(images);
    for (const auto& e : fs::directory_iterator(data))
      if (std::stoi(e.path().filename().string().substr(0, 2)) <= int(persons))
        fs::copy_file(e.path(), images + "/" + e.path().filename().string());
  }
  std::string out;
  ASSERT_EQ(
      test::runCommand(
          shellQuoted(test::toolPath("aam25d-build")) + " --multiview " + shellQuoted(images) +
              " --views 1,3,4,5 -o " + shellQuoted(dir + "/imm.aam25d") + " --fits " +
              shellQuoted(dir + "/fits.json") + " --report " + shellQuoted(dir + "/report.json") +
              // Quick mode (the sanitizer run): the prior weight given, not chosen by its 240
              // held-out fits (half of this build's instrumented time); the Release run chooses
              // it here, and the fitter fixture's build chooses its own in both runs.
              (test::quickMode() ? " --prior 1000" : ""),
          &out),
      0)
      << out;
  std::ifstream report_in(dir + "/report.json");
  const nlohmann::json r = nlohmann::json::parse(report_in);
  EXPECT_EQ(r["persons"].size(), persons);
  // The focal length is weakly determined by four views 30 degrees apart; a camcorder zoomed
  // to frame a face at 640x480 lies in this range.
  EXPECT_GT(r["focal_px"].get<double>(), 700.0);
  EXPECT_LT(r["focal_px"].get<double>(), 4000.0);
  EXPECT_LT(r["rms_px"].get<double>(), 5.5) << out;  // jaw contour included (it slides)
  for (const auto& p : r["persons"]) EXPECT_LT(p["rms_px"].get<double>(), 10.0) << p;

  const Model m = loadModel(dir + "/imm.aam25d");
  EXPECT_EQ(m.landmark_scheme, "imm58");
  EXPECT_EQ(m.landmark_count, 58);
  // One reconstructed shape per person and its two expression views (2, 6) lifted onto its
  // depths (builder/expression_shapes.h), each posed within a few pixels (all 30 persons:
  // median 3.2 px, at most 7.1 px, 2026-12-22).
  EXPECT_EQ(m.training_shapes, int(3 * persons));
  ASSERT_EQ(r["lifted_expressions"].size(), 2 * persons);
  for (const auto& l : r["lifted_expressions"])
    EXPECT_LT(l["pose_rms_px"].get<double>(), 10.0) << l;
  EXPECT_NEAR(interPupillaryDistance(m), 63.0, 1.0);            // the metric scale prior
  EXPECT_EQ(m.appearance.training_textures, int(6 * persons));  // all six images of everyone
  EXPECT_GT(m.appearance.modeCount(), 5);

  std::ifstream fits_in(dir + "/fits.json");
  const nlohmann::json fits = nlohmann::json::parse(fits_in);
  ASSERT_EQ(fits.size(), 6 * persons);
  std::vector<double> rms;
  for (const auto& f : fits) {
    EXPECT_TRUE(f["converged"].get<bool>()) << f["image"];
    EXPECT_EQ(f["p"].size(), static_cast<size_t>(m.pdm.modeCount()));
    rms.push_back(f["rms_px"].get<double>());
  }
  std::sort(rms.begin(), rms.end());
  // Expressions (images 2, 6) included; the lifted expressions took the median from 3.2 to
  // 2.1 px (all 30 persons).
  EXPECT_LT(rms[rms.size() / 2], 3.0);
  EXPECT_LT(rms.back(), 12.0);

  // The MAP fit's weight, chosen by leave-persons-out inside the 30 persons (candidates 0 to
  // 10^3.5, builder/prior_selection.h).
  // The model holds the candidate whose held-out fits came closest (the smaller weight on a
  // tie), as the report lists them.
  ASSERT_TRUE(m.prior_weight.has_value());
  EXPECT_EQ(r["prior_weight"].get<double>(), *m.prior_weight);
  if (!test::quickMode()) {
    ASSERT_GE(r["prior_candidates"].size(), 3u);
    const nlohmann::json* best = nullptr;
    for (const nlohmann::json& c : r["prior_candidates"])
      if (!best || c["mean_rms_px"] < (*best)["mean_rms_px"] ||
          (c["mean_rms_px"] == (*best)["mean_rms_px"] && c["weight"] < (*best)["weight"]))
        best = &c;
    EXPECT_EQ((*best)["weight"].get<double>(), *m.prior_weight) << r["prior_candidates"].dump();
    EXPECT_LE(*m.prior_weight, 3200.0);  // within the candidates' range, 0 to 10^3.5
  }
  EXPECT_NE(out.find(test::quickMode() ? "prior weight: 1000 (given)" : "prior weight: "),
            std::string::npos)
      << out;

  // --init dlib: PnP on the 10 points IMM shares with iBUG-68 (eye and mouth corners, lip
  // centres, subnasale, chin), then the default fit; one frontal and one turned view of four
  // persons.
  const std::string in = dir + "/in";
  fs::create_directories(in);
  const std::vector<std::string> stems =
      test::quickMode() ? std::vector<std::string>{"01-1m", "07-3m", "11-1m", "12-4f"}
                        : std::vector<std::string>{"01-1m", "07-3m", "14-1f", "22-4f"};
  for (const std::string& stem : stems) fs::copy(data + "/" + stem + ".jpg", in);
  ASSERT_EQ(test::runCommand(shellQuoted(test::toolPath("aam25d-fit")) + " --model " +
                                 shellQuoted(dir + "/imm.aam25d") + " --init dlib " +
                                 shellQuoted(in) + " -o " + shellQuoted(dir + "/dlib"),
                             &out),
            0)
      << out;
  int within = 0;
  for (const std::string& stem : stems) {
    std::ifstream fit_in(dir + "/dlib/" + stem + ".json");
    const nlohmann::json j = nlohmann::json::parse(fit_in);
    EXPECT_EQ(j["init"], "dlib");
    const Landmarks2D truth = readLandmarks(data + "/" + stem + ".dat");
    double sum = 0;
    for (size_t k = 0; k < truth.points.size(); ++k)
      sum += (Eigen::Vector2d(j["landmarks"][k][0], j["landmarks"][k][1]) - truth.points[k])
                 .squaredNorm();
    const double rms_px = std::sqrt(sum / truth.points.size());
    std::printf("%s from dlib: %.2f px\n", stem.c_str(), rms_px);
    within += rms_px < 7.5;
  }
  EXPECT_GE(within, 3);

  // The user's camera (issue 19): the model's own camera in a calibration file gives the same
  // landmarks; the images resized to 0.75 x 0.6 (another aspect ratio) and fitted through the
  // matching camera file land, scaled back, within 1 px (median) of the originals' fits.
  const auto landmarksOf = [](const std::string& json) {
    std::ifstream fit_in(json);
    const nlohmann::json j = nlohmann::json::parse(fit_in);
    std::vector<Eigen::Vector2d> points;
    for (const auto& xy : j["landmarks"]) points.emplace_back(xy[0], xy[1]);
    return points;
  };
  writeRig(dir + "/own.yml", Rig{{m.camera}, {RigidTransform()}});
  const int w = static_cast<int>(std::lround(0.75 * m.camera.width));
  const int h = static_cast<int>(std::lround(0.6 * m.camera.height));
  writeRig(dir + "/small.yml", Rig{{rescaledCamera(m.camera, w, h)}, {RigidTransform()}});
  const std::string small = dir + "/small";
  fs::create_directories(small);
  for (const std::string& stem : stems) {
    cv::Mat image = cv::imread(data + "/" + stem + ".jpg"), resized;
    cv::resize(image, resized, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    ASSERT_TRUE(cv::imwrite(small + "/" + stem + ".png", resized));
  }
  const std::string fit = shellQuoted(test::toolPath("aam25d-fit")) + " --model " +
                          shellQuoted(dir + "/imm.aam25d") + " --init dlib ";
  ASSERT_EQ(test::runCommand(fit + "--camera " + shellQuoted(dir + "/own.yml") + " " +
                                 shellQuoted(in) + " -o " + shellQuoted(dir + "/own"),
                             &out),
            0)
      << out;
  ASSERT_EQ(test::runCommand(fit + "--camera " + shellQuoted(dir + "/small.yml") + " " +
                                 shellQuoted(small) + " -o " + shellQuoted(dir + "/small-fit"),
                             &out),
            0)
      << out;
  std::vector<double> apart;
  const double sx = double(w) / m.camera.width, sy = double(h) / m.camera.height;
  for (const std::string& stem : stems) {
    const std::vector<Eigen::Vector2d> original = landmarksOf(dir + "/dlib/" + stem + ".json");
    EXPECT_EQ(landmarksOf(dir + "/own/" + stem + ".json"), original) << stem;
    std::vector<Eigen::Vector2d> back = landmarksOf(dir + "/small-fit/" + stem + ".json");
    for (Eigen::Vector2d& p : back) p = {(p.x() + 0.5) / sx - 0.5, (p.y() + 0.5) / sy - 0.5};
    double sum = 0;
    for (size_t k = 0; k < back.size(); ++k) sum += (back[k] - original[k]).squaredNorm();
    apart.push_back(std::sqrt(sum / back.size()));
    std::printf("%s at 0.75 x 0.6 through its camera file: %.2f px from the original's fit\n",
                stem.c_str(), apart.back());
  }
  std::sort(apart.begin(), apart.end());
  EXPECT_LT(0.5 * (apart[1] + apart[2]), 1.0);
  fs::remove_all(dir);
}

// --contour-slide on: the model holds curves for IMM's jaw but its chin, inspect lists them, the
// builder's own landmark fits slide them and still meet the landmarks, and a turned view fits
// with them (persons 01-06 with the prior given, to stay quick).
TEST(ImmBuild, SlidingContourModel) {
  const std::string data = test::sharedData("imm");
  if (!fs::is_directory(data)) GTEST_SKIP() << "no real data at " << data;
  const std::string dir = test::makeScratchDir("imm-sliding");
  const std::string images = dir + "/persons";
  fs::create_directories(images);
  for (const auto& e : fs::directory_iterator(data))
    if (std::stoi(e.path().filename().string().substr(0, 2)) <= 6)
      fs::copy_file(e.path(), images + "/" + e.path().filename().string());
  const std::string model = dir + "/imm.aam25d";
  std::string out;
  ASSERT_EQ(test::runCommand(shellQuoted(test::toolPath("aam25d-build")) + " --multiview " +
                                 shellQuoted(images) + " --contour-slide on --prior 1000 -o " +
                                 shellQuoted(model) + " --fits " + shellQuoted(dir + "/fits.json"),
                             &out),
            0)
      << out;
  const Model m = loadModel(model);
  std::vector<int> sliding;
  for (const ContourCurve& c : m.contour_curves) sliding.push_back(c.vertex);
  // IMM's jaw is points 0-12 with the chin at 6.
  ASSERT_GE(sliding.size(), 10u);
  for (int k : sliding) {
    EXPECT_LT(k, 13);
    EXPECT_NE(k, 6);
  }
  ASSERT_EQ(
      test::runCommand(
          shellQuoted(test::toolPath("aam25d-inspect")) + " --json " + shellQuoted(model), &out),
      0)
      << out;
  EXPECT_EQ(nlohmann::json::parse(out.substr(out.find('{')))["sliding_contour_vertices"]
                .get<std::vector<int>>(),
            sliding);
  std::ifstream fits_in(dir + "/fits.json");
  const nlohmann::json fits = nlohmann::json::parse(fits_in);
  ASSERT_EQ(fits.size(), 36u);
  std::vector<double> rms;
  for (const auto& f : fits) rms.push_back(f["rms_px"].get<double>());
  std::sort(rms.begin(), rms.end());
  EXPECT_LT(rms[rms.size() / 2], 3.0);
  // A turned view (and its landmark file as the start) fits with the slide, and
  // --contour-slide off fits the same image too.
  const std::string in = dir + "/in";
  fs::create_directories(in);
  for (const char* ext : {".jpg", ".dat"})
    fs::copy_file(data + "/03-4m" + ext, in + std::string("/03-4m") + ext);
  const std::string fit = shellQuoted(test::toolPath("aam25d-fit")) + " --model " +
                          shellQuoted(model) + " --init landmarks " + shellQuoted(in);
  ASSERT_EQ(test::runCommand(fit + " -o " + shellQuoted(dir + "/slid"), &out), 0) << out;
  ASSERT_EQ(test::runCommand(fit + " --contour-slide off -o " + shellQuoted(dir + "/fixed"), &out),
            0)
      << out;
  const Landmarks2D truth = readDat(in + "/03-4m.dat");
  for (const char* run : {"/slid", "/fixed"}) {
    const Landmarks2D fitted = readLandmarks(dir + run + "/03-4m.pts", 58);
    double sum = 0;
    for (int k = 0; k < 58; ++k) sum += (fitted.points[k] - truth.points[k]).squaredNorm();
    EXPECT_LT(std::sqrt(sum / 58), 8.0) << run;  // a seen person, turned
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aam25d
