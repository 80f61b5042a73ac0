// aam25d-fit end to end: renders of the fixture model's own instances (known landmarks) fitted
// from perturbed landmark files, as a folder, a single image with an overlay, a half-size image
// and a tracked video; and every kind of bad input refused with a message naming the file.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "common/model_file.h"
#include "datasets/landmark_io.h"
#include "datasets/synthetic_render.h"
#include "fit_fixture.h"
#include "fit_tool_fixture.h"
#include "fitter/camera_rescale.h"
#include "fitter/dlib_landmark_source.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"
#include "fitter/internal/pose.h"
#include "test_data.h"

namespace aam25d {
namespace {

using test::shellQuoted;

namespace fs = std::filesystem;
using Json = nlohmann::json;
using Points = std::vector<Eigen::Vector2d>;
using test::Clip;
using test::filesUnder;
using test::jsonPoints;
using test::perturbedLandmarks;
using test::readJson;
using test::runFit;
using test::ToolRun;
using test::writeClip;
using test::writeLandmarks;

struct Render {
  std::string image;
  Points truth;
};

// `count` instances rendered to DIR/face_K.png with perturbed landmarks in DIR/face_K.pts.
std::vector<Render> renderFolder(const std::string& dir, int count, unsigned seed) {
  const Model& model = test::fitFixtureModel();
  std::mt19937 rng(seed);
  std::vector<Render> renders;
  fs::create_directories(dir);
  for (int k = 0; k < count; ++k) {
    const ModelInstance truth = test::randomInstance(model, rng, 0.5, 0.5, 8.0 * (k - 1));
    Render r;
    r.image = dir + "/face_" + std::to_string(k) + ".png";
    r.truth = instanceLandmarks(model, truth);
    EXPECT_TRUE(cv::imwrite(r.image, test::renderForTest(model, truth, seed + k)));
    writeLandmarks(dir + "/face_" + std::to_string(k) + ".pts",
                   perturbedLandmarks(r.truth, seed + 100 + k));
    renders.push_back(r);
  }
  return renders;
}

bool allFinite(const Json& j) {
  if (j.is_number()) return std::isfinite(j.get<double>());
  if (j.is_array() || j.is_object()) {
    for (const Json& e : j)
      if (!allFinite(e)) return false;
    return true;
  }
  return !j.is_null();
}

// One fitted image's JSON record, checked field by field; returns the landmarks. `tracked`: a
// video frame, where the iteration limit is accepted too (ESFA can keep stepping along a weakly
// determined direction on the cost plateau; the landmarks are checked against the truth).
Points checkRecord(const Json& j, const std::string& init, bool tracked = false) {
  const Model& model = test::fitFixtureModel();
  const int v = model.pdm.vertexCount();
  for (const char* key :
       {"image", "algorithm", "status", "message", "iterations", "error", "cost", "landmarks",
        "shape_camera_mm", "pose", "p", "lambda", "init", "detection_box", "time_ms"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j.value("algorithm", ""), "esfa");
  const std::string status = j.value("status", "");
  if (tracked) {
    EXPECT_TRUE(status == "converged" || status == "iteration_limit") << status;
  } else {
    EXPECT_EQ(status, "converged") << j.value("message", "");
  }
  EXPECT_EQ(j.value("init", ""), init);
  EXPECT_GT(j.value("iterations", 0), 0);
  EXPECT_EQ(j["cost"].size(), static_cast<size_t>(j.value("iterations", 0)));
  EXPECT_TRUE(allFinite(j["cost"]));
  EXPECT_TRUE(allFinite(j["error"]));
  EXPECT_LT(j.value("error", 1e9), 10.0);  // grey levels; the renders have noise sigma 1
  EXPECT_TRUE(allFinite(j["time_ms"]));
  EXPECT_EQ(j["landmarks"].size(), static_cast<size_t>(v));
  EXPECT_TRUE(allFinite(j["landmarks"]));
  EXPECT_EQ(j["shape_camera_mm"].size(), static_cast<size_t>(v));
  for (const Json& row : j["shape_camera_mm"]) EXPECT_EQ(row.size(), 3u);
  EXPECT_TRUE(allFinite(j["shape_camera_mm"]));
  const Json& pose = j["pose"];
  EXPECT_EQ(pose["R"].size(), 3u);
  EXPECT_EQ(pose["t_mm"].size(), 3u);
  EXPECT_TRUE(allFinite(pose));
  EXPECT_GT(pose["t_mm"][2].get<double>(), 100.0);  // in front of the camera, mm
  for (const char* angle : {"yaw_deg", "pitch_deg", "roll_deg"}) EXPECT_TRUE(pose.contains(angle));
  EXPECT_EQ(j["p"].size(), static_cast<size_t>(model.pdm.modeCount()));
  EXPECT_EQ(j["lambda"].size(), static_cast<size_t>(model.appearance.modeCount() + 2));
  EXPECT_TRUE(allFinite(j["p"]));
  EXPECT_TRUE(allFinite(j["lambda"]));
  return jsonPoints(j["landmarks"]);
}

TEST(FitTool, FolderFromLandmarkFilesConverges) {
  const std::string dir = test::makeScratchDir("fit-tool-folder");
  const std::vector<Render> renders = renderFolder(dir + "/in", 3, 21);
  const std::string out = dir + "/out";
  const ToolRun run =
      runFit("--init landmarks " + shellQuoted(dir + "/in") + " -o " + shellQuoted(out));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("3 converged"), std::string::npos) << run.output;
  for (const Render& r : renders) {
    const std::string stem = fs::path(r.image).stem().string();
    const Json j = readJson(out + "/" + stem + ".json");
    EXPECT_EQ(j.value("image", ""), r.image);
    const Points fitted = checkRecord(j, "landmarks");
    const Points start = readPts(fs::path(r.image).replace_extension(".pts").string()).points;
    const Points written = readPts(out + "/" + stem + ".pts").points;
    ASSERT_EQ(written.size(), r.truth.size());
    const double rms = pointRms(written, r.truth);
    std::printf("%s: start %.2f px, fit %.3f px from the truth, %d iterations\n", stem.c_str(),
                pointRms(start, r.truth), rms, j.value("iterations", 0));
    EXPECT_LT(rms, 1.5);
    EXPECT_LT(pointRms(written, fitted), 1e-6);  // the .pts holds the JSON's landmarks
  }
  for (const std::string& f : filesUnder(out))
    EXPECT_NE(fs::path(f).filename().string()[0], '.') << "temporary file left: " << f;
  EXPECT_EQ(filesUnder(out).size(), 2 * renders.size());
}

TEST(FitTool, OverlayOfOneImage) {
  const std::string dir = test::makeScratchDir("fit-tool-overlay");
  const std::vector<Render> renders = renderFolder(dir, 1, 31);
  const std::string out = dir + "/out";
  const ToolRun run = runFit("--init landmarks --overlay " + shellQuoted(renders[0].image) +
                             " -o " + shellQuoted(out));
  ASSERT_EQ(run.code, 0) << run.output;
  const cv::Mat input = cv::imread(renders[0].image);
  const cv::Mat overlay = cv::imread(out + "/face_0_overlay.png");
  ASSERT_FALSE(overlay.empty());
  // The input beside a 2 x 2 grid of panels as high as it.
  EXPECT_EQ(overlay.rows, input.rows);
  EXPECT_EQ(overlay.cols, input.cols + input.rows);
  EXPECT_GT(fs::file_size(out + "/face_0_overlay.png"), fs::file_size(renders[0].image));
  // The mesh is drawn on the image, and the three mesh views are not empty.
  cv::Mat diff;
  cv::absdiff(overlay(cv::Rect(0, 0, input.cols, input.rows)), input, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  const int drawn = cv::countNonZero(diff > 40);
  const int P = input.rows / 2;
  int panel_pixels[3];
  const cv::Rect panels[3] = {
      {input.cols, 0, P, P}, {input.cols + P, 0, P, P}, {input.cols, P, P, P}};
  for (int i = 0; i < 3; ++i) {
    cv::Mat grey;
    cv::cvtColor(overlay(panels[i]), grey, cv::COLOR_BGR2GRAY);
    panel_pixels[i] = cv::countNonZero(grey > 60);
  }
  std::printf("overlay %dx%d: %d image pixels drawn; mesh views %d, %d, %d pixels\n", overlay.cols,
              overlay.rows, drawn, panel_pixels[0], panel_pixels[1], panel_pixels[2]);
  EXPECT_GT(drawn, 2000);
  for (int n : panel_pixels) EXPECT_GT(n, 2000);
  EXPECT_TRUE(fs::exists(out + "/face_0.json"));
  EXPECT_TRUE(fs::exists(out + "/face_0.pts"));
}

TEST(FitTool, HalfSizeImageFitsWithTheCameraRescaled) {
  const std::string dir = test::makeScratchDir("fit-tool-half");
  const std::vector<Render> renders = renderFolder(dir + "/full", 1, 41);
  const cv::Mat full = cv::imread(renders[0].image);
  cv::Mat half;
  cv::resize(full, half, cv::Size(full.cols / 2, full.rows / 2), 0, 0, cv::INTER_AREA);
  const std::string image = dir + "/half.png";
  ASSERT_TRUE(cv::imwrite(image, half));
  // Pixel centres: x_half = (x_full + 0.5) / 2 - 0.5.
  auto toHalf = [](Points p) {
    for (Eigen::Vector2d& x : p) x = (x.array() + 0.5) * 0.5 - 0.5;
    return p;
  };
  const Points truth = toHalf(renders[0].truth);
  writeLandmarks(dir + "/half.pts", toHalf(perturbedLandmarks(renders[0].truth, 42)));
  const std::string out = dir + "/out";
  const ToolRun run = runFit("--init landmarks " + shellQuoted(image) + " -o " + shellQuoted(out));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("warning"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("rescaled"), std::string::npos) << run.output;
  const Json j = readJson(out + "/half.json");
  EXPECT_TRUE(j.value("camera_rescaled", false));
  const double rms = pointRms(checkRecord(j, "landmarks"), truth);
  std::printf("half-size image: %.3f px (half-size pixels) from the truth\n", rms);
  EXPECT_LT(rms, 1.0);
}

// A calibration file holding one camera, as OpenCV writes one (K1, D1, image_size).
void writeCameraFile(const std::string& path, const Camera& camera, bool with_k = true) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  cv::Mat K(3, 3, CV_64F), D(1, static_cast<int>(camera.D.size()), CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = camera.K(r, c);
  for (int i = 0; i < camera.D.size(); ++i) D.at<double>(0, i) = camera.D[i];
  fs << "num_cameras" << 1;
  if (with_k) fs << "K1" << K;
  fs << "D1" << D << "image_size" << cv::Size(camera.width, camera.height);
}

// The model's own camera given back in a calibration file changes nothing, bit for bit; the JSON
// names the file as the camera's source.
TEST(FitTool, CameraFileOfTheModelsOwnCameraGivesIdenticalLandmarks) {
  const std::string dir = test::makeScratchDir("fit-tool-camera-own");
  renderFolder(dir + "/in", 1, 61);
  writeCameraFile(dir + "/own.yml", test::fitFixtureModel().camera);
  const std::string in = shellQuoted(dir + "/in/face_0.png");
  ASSERT_EQ(runFit("--init landmarks " + in + " -o " + shellQuoted(dir + "/a")).code, 0);
  const ToolRun run = runFit("--init landmarks --camera " + shellQuoted(dir + "/own.yml") + " " +
                             in + " -o " + shellQuoted(dir + "/b"));
  ASSERT_EQ(run.code, 0) << run.output;
  const Json a = readJson(dir + "/a/face_0.json"), b = readJson(dir + "/b/face_0.json");
  EXPECT_EQ(a["landmarks"], b["landmarks"]);
  EXPECT_EQ(a["camera"]["source"], "model");
  EXPECT_EQ(b["camera"]["source"], dir + "/own.yml");
  EXPECT_EQ(a["camera"]["K"], b["camera"]["K"]);
}

// Images resized to 0.75 x 0.6 (another aspect ratio, so the model's camera cannot be rescaled to
// them) fitted through the matching camera file: the landmarks, scaled back, land where the
// original images' fits do (the issue: within 1 px median).
TEST(FitTool, CameraFileFitsImagesOfAnotherAspectRatio) {
  const std::string dir = test::makeScratchDir("fit-tool-camera-aspect");
  const int n = 3;
  renderFolder(dir + "/full", n, 71);
  const Model& model = test::fitFixtureModel();
  const int w = static_cast<int>(std::lround(0.75 * model.camera.width));
  const int h = static_cast<int>(std::lround(0.6 * model.camera.height));
  const double sx = double(w) / model.camera.width, sy = double(h) / model.camera.height;
  fs::create_directories(dir + "/small");
  for (int k = 0; k < n; ++k) {
    const std::string name = "/face_" + std::to_string(k);
    cv::Mat small;
    cv::resize(cv::imread(dir + "/full" + name + ".png"), small, cv::Size(w, h), 0, 0,
               cv::INTER_AREA);
    ASSERT_TRUE(cv::imwrite(dir + "/small" + name + ".png", small));
    Points start = readLandmarks(dir + "/full" + name + ".pts", 68).points;
    for (Eigen::Vector2d& p : start) p = {(p.x() + 0.5) * sx - 0.5, (p.y() + 0.5) * sy - 0.5};
    writeLandmarks(dir + "/small" + name + ".pts", start);
  }
  writeCameraFile(dir + "/small.yml", rescaledCamera(model.camera, w, h));
  // Without the camera file: another aspect ratio, a photograph of an unknown camera, fitted
  // through the default field of view, which the JSON names.
  const ToolRun assumed = runFit("--init landmarks " + shellQuoted(dir + "/small/face_0.png") +
                                 " -o " + shellQuoted(dir + "/assumed"));
  ASSERT_EQ(assumed.code, 0) << assumed.output;
  EXPECT_NE(assumed.output.find("field of view"), std::string::npos) << assumed.output;
  EXPECT_EQ(readJson(dir + "/assumed/face_0.json")["camera"]["source"], "field of view");
  // The camera file with images of another aspect ratio than its own: refused, naming both.
  const ToolRun mismatch =
      runFit("--init landmarks --camera " + shellQuoted(dir + "/small.yml") + " " +
             shellQuoted(dir + "/full/face_0.png") + " -o " + shellQuoted(dir + "/refused"));
  EXPECT_EQ(mismatch.code, 1) << mismatch.output;
  EXPECT_NE(mismatch.output.find("small.yml"), std::string::npos) << mismatch.output;
  EXPECT_NE(mismatch.output.find("face_0.png"), std::string::npos) << mismatch.output;
  EXPECT_FALSE(fs::exists(dir + "/refused"));
  ASSERT_EQ(runFit("--init landmarks " + shellQuoted(dir + "/full") + " -o " +
                   shellQuoted(dir + "/fit-full"))
                .code,
            0);
  const ToolRun run =
      runFit("--init landmarks --camera " + shellQuoted(dir + "/small.yml") + " " +
             shellQuoted(dir + "/small") + " -o " + shellQuoted(dir + "/fit-small"));
  ASSERT_EQ(run.code, 0) << run.output;
  std::vector<double> apart;
  for (int k = 0; k < n; ++k) {
    const std::string name = "/face_" + std::to_string(k) + ".json";
    const Json small = readJson(dir + "/fit-small" + name);
    EXPECT_EQ(small["camera"]["source"], dir + "/small.yml");
    EXPECT_FALSE(small.value("camera_rescaled", true));
    Points back = jsonPoints(small["landmarks"]);
    for (Eigen::Vector2d& p : back) p = {(p.x() + 0.5) / sx - 0.5, (p.y() + 0.5) / sy - 0.5};
    apart.push_back(pointRms(back, jsonPoints(readJson(dir + "/fit-full" + name)["landmarks"])));
  }
  std::sort(apart.begin(), apart.end());
  std::printf(
      "0.75 x 0.6 images through their camera file: %.3f / %.3f / %.3f px (full-size "
      "pixels) from the full-size fits\n",
      apart[0], apart[1], apart[2]);
  EXPECT_LT(apart[n / 2], 1.0);
}

// --focal: an uncalibrated pinhole per image size, recorded in the JSON, with a warning.
TEST(FitTool, FocalLengthGivesAPinholeAtTheImageCentre) {
  const std::string dir = test::makeScratchDir("fit-tool-focal");
  renderFolder(dir + "/in", 1, 81);
  const double f = test::fitFixtureModel().camera.K(0, 0);
  const ToolRun run =
      runFit("--init landmarks --focal " + std::to_string(f) + " " +
             shellQuoted(dir + "/in/face_0.png") + " -o " + shellQuoted(dir + "/out"));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("focal length's error"), std::string::npos) << run.output;
  const Json j = readJson(dir + "/out/face_0.json");
  EXPECT_EQ(j["camera"]["source"], "focal");
  const Model& model = test::fitFixtureModel();
  EXPECT_NEAR(j["camera"]["K"][0][0].get<double>(), f, 1e-3);
  EXPECT_NEAR(j["camera"]["K"][0][2].get<double>(), 0.5 * (model.camera.width - 1), 1e-9);
  EXPECT_NEAR(j["camera"]["K"][1][2].get<double>(), 0.5 * (model.camera.height - 1), 1e-9);
  EXPECT_NE(j.value("status", ""), "diverged");
}

TEST(FitTool, TracksAVideoFromTheLandmarksOfItsFirstFrame) {
  const std::string dir = test::makeScratchDir("fit-tool-video");
  const int frames = 6;
  const Clip clip = writeClip(dir, frames, 51);
  writeLandmarks(dir + "/clip.pts", perturbedLandmarks(clip.truth[0], 52));
  const std::string out = dir + "/out";
  const ToolRun run =
      runFit("--init landmarks --overlay " + shellQuoted(clip.path) + " -o " + shellQuoted(out));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("re-detections"), std::string::npos) << run.output;
  const Json j = readJson(out + "/clip.json");
  EXPECT_EQ(j.value("video", ""), clip.path);
  ASSERT_EQ(j["frames"].size(), static_cast<size_t>(frames));
  const int converged = j["summary"].value("converged", -1);
  EXPECT_EQ(converged + j["summary"].value("iteration_limit", -1), frames);
  EXPECT_GE(converged, frames - 2);
  double worst = 0;
  for (int f = 0; f < frames; ++f) {
    const Json& fr = j["frames"][f];
    EXPECT_EQ(fr.value("frame", -1), f);
    EXPECT_FALSE(fr.value("redetected", true));
    const Points fitted = checkRecord(fr, f == 0 ? "landmarks" : "tracked", true);
    const double rms = pointRms(fitted, clip.truth[f]);
    worst = std::max(worst, rms);
    char name[64];
    std::snprintf(name, sizeof name, "/clip_pts/clip_%06d.pts", f);
    const Points written = readPts(out + name).points;
    EXPECT_LT(pointRms(written, fitted), 1e-6);
    EXPECT_LT(rms, 1.5) << "frame " << f;
  }
  std::printf(
      "video: %d frames, %d converged, worst frame %.3f px from the truth, mean %.1f "
      "iterations\n",
      frames, converged, worst, j["summary"].value("mean_iterations", 0.0));
  cv::VideoCapture overlay(out + "/clip_overlay.mp4");
  ASSERT_TRUE(overlay.isOpened());
  int overlay_frames = 0;
  cv::Mat frame;
  while (overlay.read(frame)) {
    EXPECT_EQ(frame.rows, test::fitFixtureModel().camera.height);
    ++overlay_frames;
  }
  EXPECT_EQ(overlay_frames, frames);
  for (const std::string& f : filesUnder(out))
    EXPECT_NE(fs::path(f).filename().string()[0], '.') << "temporary file left: " << f;
}

// The Viola-Jones start. OpenCV's Haar cascade finds few of the fixture's renders (and the fixture
// model stores no box relation for its synthetic faces), so this checks the bookkeeping on one
// training capture it does find, next to an image without a face: exit 0, the box recorded.
TEST(FitTool, DetectorStartRecordsTheBoxAndNoFaceImages) {
  const std::string dir = test::makeScratchDir("fit-tool-detector");
  fs::create_directories(dir + "/in");
  const std::string capture =
      fs::path(test::fitFixtureModelPath()).parent_path().string() + "/cap/faces/cam1/face_002.png";
  ASSERT_TRUE(fs::exists(capture));
  fs::copy_file(capture, dir + "/in/face.png");
  const Model& model = test::fitFixtureModel();
  ASSERT_TRUE(cv::imwrite(dir + "/in/blank.png", cv::Mat(model.camera.height, model.camera.width,
                                                         CV_8UC3, cv::Scalar(128, 128, 128))));
  const std::string out = dir + "/out";
  const ToolRun run =
      runFit("--init detector " + shellQuoted(dir + "/in") + " -o " + shellQuoted(out));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("1 no face"), std::string::npos) << run.output;
  const Json face = readJson(out + "/face.json");
  EXPECT_EQ(face.value("init", ""), "detector");
  EXPECT_NE(face.value("status", ""), "no_face");
  ASSERT_TRUE(face["detection_box"].is_object());
  EXPECT_GT(face["detection_box"].value("width", 0), 100);
  EXPECT_TRUE(fs::exists(out + "/face.pts"));
  const Json blank = readJson(out + "/blank.json");
  EXPECT_EQ(blank.value("status", ""), "no_face");
  EXPECT_TRUE(blank["detection_box"].is_null());
  EXPECT_FALSE(fs::exists(out + "/blank.pts"));
  std::printf("detector: box %s, %s after %d iterations\n", face["detection_box"].dump().c_str(),
              face.value("status", "").c_str(), face.value("iterations", 0));
}

// ---------------------------------------------------------------------------------------------
// Bad input: a non-zero exit below 128, a message naming the file, nothing written.

void expectRefused(const ToolRun& run, const std::string& names, const std::string& out,
                   const std::string& says = "") {
  EXPECT_GT(run.code, 0) << run.output;
  EXPECT_LT(run.code, 128) << run.output;
  EXPECT_NE(run.output.find(names), std::string::npos) << run.output;
  if (!says.empty()) {
    EXPECT_NE(run.output.find(says), std::string::npos) << run.output;
  }
  EXPECT_TRUE(filesUnder(out).empty()) << run.output;
  std::printf("exit %d: %s", run.code, run.output.substr(0, run.output.find('\n') + 1).c_str());
}

std::string blankImage(const std::string& path) {
  const Model& model = test::fitFixtureModel();
  EXPECT_TRUE(cv::imwrite(
      path, cv::Mat(model.camera.height, model.camera.width, CV_8UC3, cv::Scalar(128, 128, 128))));
  return path;
}

TEST(FitTool, RefusesAMissingModel) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  const std::string image = blankImage(dir + "/a.png");
  const std::string model = dir + "/none.aam25d";
  expectRefused(runFit(shellQuoted(image) + " -o " + shellQuoted(dir + "/out"), model), model,
                dir + "/out");
}

TEST(FitTool, RefusesATruncatedModel) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  const std::string image = blankImage(dir + "/a.png");
  const std::string model = dir + "/truncated.aam25d";
  fs::copy_file(test::fitFixtureModelPath(), model);
  fs::resize_file(model, fs::file_size(model) / 2);
  expectRefused(runFit(shellQuoted(image) + " -o " + shellQuoted(dir + "/out"), model), model,
                dir + "/out");
}

TEST(FitTool, RefusesAShapeOnlyModel) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  const std::string image = blankImage(dir + "/a.png");
  Model shape_only = test::fitFixtureModel();
  shape_only.appearance = AppearanceModel{};
  shape_only.base_mesh = BaseMeshGeometry{};
  shape_only.coarse_levels.clear();
  const std::string model = dir + "/shape_only.aam25d";
  saveModel(shape_only, model);
  expectRefused(runFit(shellQuoted(image) + " -o " + shellQuoted(dir + "/out"), model), model,
                dir + "/out", "appearance");
}

TEST(FitTool, RefusesAMissingInput) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  expectRefused(runFit(shellQuoted(dir + "/nothing.png") + " -o " + shellQuoted(dir + "/out")),
                dir + "/nothing.png", dir + "/out", "no such file");
}

TEST(FitTool, RefusesAFileThatIsNeitherImageNorVideo) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  std::ofstream(dir + "/notes.txt") << "not a picture\n";
  expectRefused(runFit(shellQuoted(dir + "/notes.txt") + " -o " + shellQuoted(dir + "/out")),
                dir + "/notes.txt", dir + "/out", "neither an image nor a video");
  std::ofstream(dir + "/broken.png") << "\x89PNG garbage";
  expectRefused(runFit(shellQuoted(dir + "/broken.png") + " -o " + shellQuoted(dir + "/out")),
                dir + "/broken.png", dir + "/out", "cannot read the image");
  std::ofstream(dir + "/broken.avi") << "RIFF garbage";
  expectRefused(runFit(shellQuoted(dir + "/broken.avi") + " -o " + shellQuoted(dir + "/out")),
                dir + "/broken.avi", dir + "/out", "video");
}

TEST(FitTool, RefusesAnEmptyFolder) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  fs::create_directories(dir + "/empty");
  expectRefused(runFit(shellQuoted(dir + "/empty") + " -o " + shellQuoted(dir + "/out")),
                dir + "/empty", dir + "/out");
}

TEST(FitTool, NoFaceInASingleImageIsAnError) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  const std::string image = blankImage(dir + "/blank.png");
  expectRefused(runFit(shellQuoted(image) + " -o " + shellQuoted(dir + "/out")), image,
                dir + "/out", "no face detected in");
}

TEST(FitTool, NoFaceInAFolderIsRecorded) {
  const std::string dir = test::makeScratchDir("fit-tool-noface");
  fs::create_directories(dir + "/in");
  blankImage(dir + "/in/blank_1.png");
  blankImage(dir + "/in/blank_2.png");
  const std::string out = dir + "/out";
  const ToolRun run = runFit(shellQuoted(dir + "/in") + " -o " + shellQuoted(out));
  // Nothing fitted at all: exit 1, but each image has its record.
  EXPECT_EQ(run.code, 1) << run.output;
  EXPECT_NE(run.output.find("2 no face"), std::string::npos) << run.output;
  for (const char* stem : {"blank_1", "blank_2"}) {
    const Json j = readJson(out + "/" + stem + ".json");
    EXPECT_EQ(j.value("status", ""), "no_face");
    EXPECT_TRUE(j["landmarks"].empty());
    EXPECT_TRUE(j["pose"].is_null());
    EXPECT_FALSE(fs::exists(out + "/" + stem + ".pts"));
  }
}

TEST(FitTool, RefusesAnImageOfAnotherAspectRatio) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  const Model& model = test::fitFixtureModel();
  const std::string image = dir + "/wide.png";
  const int w = model.camera.width, h = model.camera.height / 2;
  ASSERT_TRUE(cv::imwrite(image, cv::Mat(h, w, CV_8UC3, cv::Scalar(90, 90, 90))));
  const std::string image_size = std::to_string(w) + "x" + std::to_string(h);
  const std::string model_size =
      std::to_string(model.camera.width) + "x" + std::to_string(model.camera.height);
  const ToolRun run = runFit(shellQuoted(image) + " -o " + shellQuoted(dir + "/out"));
  expectRefused(run, image, dir + "/out", image_size);
  EXPECT_NE(run.output.find(model_size), std::string::npos) << run.output;
}

TEST(FitTool, RefusesMissingOrWrongLandmarkFiles) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  const std::string image = blankImage(dir + "/a.png");
  expectRefused(
      runFit("--init landmarks " + shellQuoted(image) + " -o " + shellQuoted(dir + "/out")), image,
      dir + "/out", "no landmark file");
  writeLandmarks(dir + "/a.pts", Points(5, Eigen::Vector2d(100, 100)));
  expectRefused(
      runFit("--init landmarks " + shellQuoted(image) + " -o " + shellQuoted(dir + "/out")),
      dir + "/a.pts", dir + "/out", "holds 5 points, expected 68");
}

TEST(FitTool, RefusesAnOutputFolderItCannotCreate) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  const std::string image = blankImage(dir + "/a.png");
  std::ofstream(dir + "/file") << "x";
  const ToolRun run = runFit(shellQuoted(image) + " -o " + shellQuoted(dir + "/file/out"));
  expectRefused(run, dir + "/file/out", dir + "/file/out", "output folder");
}

// The default start (--init auto) of a 68-point model: dlib's points where dlib finds the face,
// and the fit lands on the truth; an image without a face is recorded as such.
TEST(FitTool, DefaultStartIsDlibForAnIbug68Model) {
  if (!fs::exists(kDefaultDlibPredictorPath)) GTEST_SKIP() << "no " << kDefaultDlibPredictorPath;
  const std::string dir = test::makeScratchDir("fit-tool-auto");
  fs::create_directories(dir + "/in");
  const std::vector<Render> renders = renderFolder(dir + "/in", 3, 61);
  const Model& model = test::fitFixtureModel();
  ASSERT_TRUE(cv::imwrite(dir + "/in/blank.png", cv::Mat(model.camera.height, model.camera.width,
                                                         CV_8UC3, cv::Scalar(128, 128, 128))));
  const std::string out = dir + "/out";
  const ToolRun run = runFit(shellQuoted(dir + "/in") + " -o " + shellQuoted(out));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_EQ(readJson(out + "/blank.json").value("status", ""), "no_face");
  int from_dlib = 0;
  for (const Render& r : renders) {
    const Json j = readJson(out + "/" + fs::path(r.image).stem().string() + ".json");
    if (j.value("init", "") != "dlib") continue;
    ++from_dlib;
    EXPECT_TRUE(j["detection_box"].is_null());
    const double error = pointRms(jsonPoints(j["landmarks"]), r.truth);
    std::printf("%s from dlib: %.2f px from the truth\n", r.image.c_str(), error);
    EXPECT_LT(error, 2.0) << r.image;
  }
  EXPECT_GE(from_dlib, 2) << run.output;
}

// dlib's search scores a face turned by about 30 degrees below its threshold, and sometimes a
// patch of background above it. The fixture's capture face_010 is such a face: before the near
// misses were starts, the cascade's box started it and the fit ended 359 px off. Every box
// dlib found or nearly found is a start, and the fit the model explains best is taken; a
// background without a face, where dlib nearly takes some patches, stays without one.
TEST(FitTool, FitsTheFaceAmongTheDetectorsNearMisses) {
  if (!fs::exists(kDefaultDlibPredictorPath)) GTEST_SKIP() << "no " << kDefaultDlibPredictorPath;
  const std::string dir = test::makeScratchDir("fit-tool-near-miss");
  fs::create_directories(dir + "/in");
  const fs::path capture = fs::path(test::fitFixtureModelPath()).parent_path() / "cap";
  fs::copy_file(capture / "faces/cam1/face_010.png", dir + "/in/face.png");
  const Model& model = test::fitFixtureModel();
  const cv::Size size(model.camera.width, model.camera.height);
  ASSERT_TRUE(cv::imwrite(dir + "/in/background.png", makeProceduralBackground(size, 91)));
  const std::string out = dir + "/out";
  const ToolRun run = runFit(shellQuoted(dir + "/in") + " -o " + shellQuoted(out));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("1 no face"), std::string::npos) << run.output;
  EXPECT_EQ(readJson(out + "/background.json").value("status", ""), "no_face");

  const Json face = readJson(out + "/face.json");
  EXPECT_EQ(face.value("init", ""), "dlib");
  EXPECT_GE(face.value("starts_tried", 0), 2);
  Points truth;
  const Json captured = readJson((capture / "truth.json").string());
  for (const Json& f : captured["faces"])
    if (f.value("name", "") == "face_010") truth = jsonPoints(f["landmarks2d"][0]);
  ASSERT_EQ(truth.size(), model.landmark_count);
  const double error = pointRms(jsonPoints(face["landmarks"]), truth);
  std::printf("face_010: %d starts, %.2f px from the truth\n", face.value("starts_tried", 0),
              error);
  EXPECT_LT(error, 2.0);
}

// --init dlib places the model on the points its scheme shares with iBUG-68; a scheme the
// table does not know shares none: a usage error naming the scheme, nothing written.
TEST(FitTool, InitDlibRefusesASchemeWithoutEnoughIbugPoints) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  const std::string image = blankImage(dir + "/a.png");
  Model custom = test::fitFixtureModel();
  custom.landmark_scheme = "custom68";
  saveModel(custom, dir + "/custom.aam25d");
  const ToolRun run =
      runFit("--init dlib " + shellQuoted(image) + " -o " + shellQuoted(dir + "/out"),
             dir + "/custom.aam25d");
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_NE(run.output.find("iBUG-68"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("custom68"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// A calibration file without K1, --camera with --focal, a non-positive focal: clear errors, exit
// 1 (a file's problem) or 2 (usage), nothing written.
TEST(FitTool, RefusesBadCameras) {
  const std::string dir = test::makeScratchDir("fit-tool-bad-camera");
  const std::string image = blankImage(dir + "/a.png");
  const std::string out = " -o " + shellQuoted(dir + "/out");
  writeCameraFile(dir + "/nok.yml", test::fitFixtureModel().camera, false);
  expectRefused(
      runFit("--camera " + shellQuoted(dir + "/nok.yml") + " " + shellQuoted(image) + out),
      "nok.yml", dir + "/out", "K1");
  expectRefused(
      runFit("--camera " + shellQuoted(dir + "/none.yml") + " " + shellQuoted(image) + out),
      "none.yml", dir + "/out");
  for (const std::string& args :
       {"--camera " + shellQuoted(dir + "/nok.yml") + " --focal 800 " + shellQuoted(image) + out,
        "--focal 0 " + shellQuoted(image) + out, "--focal -5 " + shellQuoted(image) + out,
        "--focal inf " + shellQuoted(image) + out}) {
    const ToolRun run = runFit(args);
    EXPECT_EQ(run.code, 2) << args << "\n" << run.output;
  }
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// The options `aam25d-fit --help` lists, and those README.md lists ("All of aam25d-fit's
// options ..."): the same set.
TEST(FitTool, HelpAndReadmeListTheSameOptions) {
  std::string help;
  ASSERT_EQ(test::runCommand(shellQuoted(test::toolPath("aam25d-fit")) + " --help", &help), 0);
  std::set<std::string> from_help;
  std::istringstream lines(help);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("  -", 0) != 0) continue;
    // The option column: up to the first run of two spaces after the flags.
    std::string column = line.substr(2, line.find("  ", 2) - 2);
    std::istringstream flags(column);
    for (std::string word; flags >> word;)
      if (word[0] == '-') from_help.insert(word.substr(0, word.find(',')));
  }
  std::ifstream readme(std::string(AAM25D_SOURCE_DIR) + "/README.md");
  const std::string text((std::istreambuf_iterator<char>(readme)), {});
  const size_t start = text.find("All of `aam25d-fit`'s options");
  ASSERT_NE(start, std::string::npos) << "README.md lists no aam25d-fit options";
  const std::string list = text.substr(start, text.find(';', start) - start);
  std::set<std::string> from_readme;
  for (size_t i = list.find('`'); i != std::string::npos; i = list.find('`', i + 1)) {
    const size_t end = list.find('`', i + 1);
    if (end == std::string::npos) break;
    const std::string word = list.substr(i + 1, end - i - 1);
    if (!word.empty() && word[0] == '-') from_readme.insert(word);
    i = end;
  }
  EXPECT_EQ(from_help, from_readme);
  EXPECT_GE(from_help.size(), 15u);
}

// --version: the version and the model format, exit 0, for every tool.
TEST(FitTool, EveryToolPrintsItsVersion) {
  for (const char* tool : {"aam25d-fit", "aam25d-build", "aam25d-inspect", "aam25d-calib",
                           "aam25d-synth", "aam25d-check-synthetic", "aam25d-landmark"}) {
    if (!fs::exists(test::toolPath(tool))) continue;  // aam25d-landmark: built with dlib only
    std::string out;
    EXPECT_EQ(test::runCommand(shellQuoted(test::toolPath(tool)) + " --version", &out), 0) << tool;
    EXPECT_NE(out.find(std::string(tool) + " (aam25d) "), std::string::npos) << out;
    EXPECT_NE(out.find("model files: format 1."), std::string::npos) << out;
  }
}

// --quiet: no progress and per-video lines, the summary stays; --verbose: a line per image.
TEST(FitTool, QuietAndVerbose) {
  const std::string dir = test::makeScratchDir("fit-tool-verbosity");
  renderFolder(dir + "/in", 2, 91);
  const ToolRun quiet = runFit("--init landmarks --quiet " + shellQuoted(dir + "/in") + " -o " +
                               shellQuoted(dir + "/q"));
  ASSERT_EQ(quiet.code, 0) << quiet.output;
  EXPECT_EQ(quiet.output.find("fitting:"), std::string::npos) << quiet.output;
  EXPECT_NE(quiet.output.find("aam25d-fit: 2 inputs"), std::string::npos) << quiet.output;
  const ToolRun verbose = runFit("--init landmarks --verbose " + shellQuoted(dir + "/in") + " -o " +
                                 shellQuoted(dir + "/v"));
  ASSERT_EQ(verbose.code, 0) << verbose.output;
  EXPECT_NE(verbose.output.find("face_0.png: "), std::string::npos) << verbose.output;
  EXPECT_NE(verbose.output.find("face_1.png: "), std::string::npos) << verbose.output;
  EXPECT_NE(verbose.output.find("start landmarks"), std::string::npos) << verbose.output;
}

TEST(FitTool, UsageErrorsExitWithTwo) {
  const std::string dir = test::makeScratchDir("fit-tool-bad");
  const std::string image = blankImage(dir + "/a.png");
  const std::string out = " -o " + shellQuoted(dir + "/out");
  for (const std::string& args :
       {"--algorithm xyz " + shellQuoted(image) + out,
        "--robust-scale fraction:2 " + shellQuoted(image) + out,
        "--init magic " + shellQuoted(image) + out, shellQuoted(image),
        "--max-iterations 0 " + shellQuoted(image) + out, "--prior -1 " + shellQuoted(image) + out,
        "--prior nan " + shellQuoted(image) + out, "--levels some " + shellQuoted(image) + out,
        "--anchors 0 " + shellQuoted(image) + out, "--anchors 2 " + shellQuoted(image) + out,
        "--detector mtcnn " + shellQuoted(image) + out, "--detector " + shellQuoted(image),
        "--pixel-noise gaussian " + shellQuoted(image) + out,
        "--contour-slide on " + shellQuoted(image) + out}) {
    const ToolRun run = runFit(args);
    EXPECT_EQ(run.code, 2) << args << "\n" << run.output;
    EXPECT_NE(run.output.find("usage:"), std::string::npos) << run.output;
  }
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

}  // namespace
}  // namespace aam25d
