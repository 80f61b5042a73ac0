// The files of a tracked video's run (fitter/tools/video_run.h): the frame log and its torn or
// corrupt lines, VIDEO.json assembled from the log, the identity check of --resume; and a fit
// record read back exactly as aam25d-fit wrote it (fitter/tools/fit_output.h).
#include "fitter/tools/video_run.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "common/error.h"
#include "fitter/tools/fit_output.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

Json frameRecord(int frame) { return {{"frame", frame}, {"x", 0.1 * frame}}; }

std::vector<Json> readAll(const std::string& path, FrameLogContents* contents) {
  std::vector<Json> records;
  *contents = readFrameLog(path, [&](const Json& j) { records.push_back(j); });
  return records;
}

TEST(FrameLog, AppendsOneLinePerRecordAndReadsThemBack) {
  const std::string dir = test::makeScratchDir("frame-log");
  const std::string path = dir + "/v.frames.jsonl";
  {
    FrameLog log(path, 0);
    for (int f = 0; f < 4; ++f) log.append(frameRecord(f));
  }
  FrameLogContents c;
  const std::vector<Json> records = readAll(path, &c);
  ASSERT_EQ(c.frames, 4);
  EXPECT_FALSE(c.torn);
  EXPECT_EQ(c.good_bytes, fs::file_size(path));
  for (int f = 0; f < 4; ++f) EXPECT_EQ(records[f], frameRecord(f));
  // Reopened to continue: the records kept, new ones after them; 0 bytes kept starts anew.
  {
    FrameLog log(path, c.good_bytes);
    log.append(frameRecord(4));
  }
  EXPECT_EQ(readAll(path, &c).size(), 5u);
  { FrameLog log(path, 0); }
  EXPECT_EQ(readAll(path, &c).size(), 0u);
  fs::remove_all(dir);
}

// A kill or power cut can leave the last line without its newline or cut in the middle: that
// line is left out (its frame is done again) and the log is cut back to the complete lines.
TEST(FrameLog, TornLastLineIsLeftOutAndCutOff) {
  const std::string dir = test::makeScratchDir("frame-log-torn");
  const std::string path = dir + "/v.frames.jsonl";
  for (const std::string& tail :
       {std::string("{\"frame\": 3, \"x\""), std::string("{\"frame\": 3}")}) {
    {
      FrameLog log(path, 0);
      for (int f = 0; f < 3; ++f) log.append(frameRecord(f));
    }
    const std::uintmax_t complete = fs::file_size(path);
    std::ofstream(path, std::ios::app) << tail;  // no newline: torn
    FrameLogContents c;
    EXPECT_EQ(readAll(path, &c).size(), 3u) << tail;
    EXPECT_TRUE(c.torn);
    EXPECT_EQ(c.good_bytes, complete);
    { FrameLog log(path, c.good_bytes); }
    EXPECT_EQ(fs::file_size(path), complete);
  }
  fs::remove_all(dir);
}

TEST(FrameLog, CorruptLinesAndFramesOutOfOrderAreRefusedNamingTheLine) {
  const std::string dir = test::makeScratchDir("frame-log-corrupt");
  const std::string path = dir + "/v.frames.jsonl";
  auto expectRefused = [&](const std::string& text, const std::string& message) {
    std::ofstream(path) << text;
    try {
      FrameLogContents c;
      readAll(path, &c);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  };
  expectRefused("{\"frame\": 0}\n{oops\n{\"frame\": 2}\n", "line 2 is not a JSON record");
  expectRefused("{\"frame\": 0}\n{\"frame\": 2}\n", "line 2 holds frame 2 where frame 1");
  expectRefused("{\"frame\": 1}\n", "line 1 holds frame 1 where frame 0");
  try {
    FrameLogContents c;
    readAll(dir + "/none.jsonl", &c);
    ADD_FAILURE() << "a missing log was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("none.jsonl"), std::string::npos);
  }
  fs::remove_all(dir);
}

// The finished VIDEO.json: the header's fields, the summary and the log's records, in order.
TEST(FrameLog, FinishedVideoJsonHoldsTheHeaderSummaryAndEveryFrame) {
  const std::string dir = test::makeScratchDir("frame-log-json");
  const VideoRunFiles files(dir, "v");
  EXPECT_EQ(files.log_name, "v.frames.jsonl");
  {
    FrameLog log(files.log, 0);
    for (int f = 0; f < 3; ++f) log.append(frameRecord(f));
  }
  const Json header = {{"video", "v.mp4"}, {"run", {{"threads", 1}}}};
  const Json summary = {{"frames", 3}};
  writeFinishedVideoJson(files.json, header, summary, files.log, 3);
  std::ifstream in(files.json);
  const Json j = Json::parse(in);
  EXPECT_EQ(j["video"], "v.mp4");
  EXPECT_EQ(j["run"], header["run"]);
  EXPECT_EQ(j["summary"], summary);
  ASSERT_EQ(j["frames"].size(), 3u);
  for (int f = 0; f < 3; ++f) EXPECT_EQ(j["frames"][f], frameRecord(f));
  // The header alone, the frames parsed past (what --resume reads of a finished video).
  const Json head = readVideoJsonHeader(files.json);
  EXPECT_FALSE(head.contains("frames"));
  EXPECT_EQ(head["run"], header["run"]);
  EXPECT_EQ(head["summary"], summary);
  std::ofstream(dir + "/broken.json") << "{\"run\": {";
  EXPECT_THROW(readVideoJsonHeader(dir + "/broken.json"), Error);
  writeFinishedVideoJson(files.json, header, summary, files.log, 0);
  std::ifstream in0(files.json);
  EXPECT_EQ(Json::parse(in0)["frames"], Json::array());
  EXPECT_THROW(writeFinishedVideoJson(files.json, header, summary, files.log, 4), Error);
  fs::remove_all(dir);
}

TEST(RunMismatch, NamesTheFirstFieldThatDiffers) {
  const Json a = {{"algorithm", "esfa"}, {"threads", 1}, {"video", "/v.mp4"}};
  EXPECT_FALSE(runMismatch(a, a));
  Json b = a;
  b["threads"] = 2;
  EXPECT_EQ(runMismatch(a, b).value_or(""), "threads: 1 (this run: 2)");
  Json c = a;
  c.erase("video");
  EXPECT_EQ(runMismatch(a, c).value_or(""), "video: \"/v.mp4\" (this run: none)");
  EXPECT_EQ(runMismatch(c, a).value_or(""), "video: none (this run: \"/v.mp4\")");
}

// Every number of a record comes back as the same double (a resumed tracker starts from
// them), whatever its digits.
TEST(FitRecordJson, ReadsBackExactlyWhatItWrote) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  FitRecord r;
  r.image = "clip.avi";
  r.frame = 12;
  r.frame_time_s = 12 / 29.97;
  r.redetected = true;
  r.lost = false;
  r.image_size = {640, 480};
  r.init = "detector";
  r.detection = cv::Rect(10, 20, 30, 40);
  r.detector = "haar";
  r.time_ms = u(rng);
  FitResult& f = r.fit;
  f.status = FitStatus::kIterationLimit;
  f.algorithm = Algorithm::kErsfa;
  f.p = Eigen::VectorXd::NullaryExpr(7, [&] { return u(rng) / 3; });
  f.lambda = Eigen::VectorXd::NullaryExpr(12, [&] { return u(rng) / 7; });
  for (int k = 0; k < 5; ++k) f.landmarks.emplace_back(u(rng) / 11, u(rng) / 13);
  f.shape_camera = Eigen::Matrix3Xd::NullaryExpr(3, 5, [&] { return u(rng) / 17; });
  f.head_pose.pdm_to_camera.R = Eigen::Matrix3d::NullaryExpr([&] { return u(rng) / 1e3; });
  f.head_pose.pdm_to_camera.t = Eigen::Vector3d(u(rng), u(rng), 1000 + u(rng));
  f.head_pose.yaw = u(rng) / 19;
  f.iterations = 40;
  f.level_iterations = {10, 30};
  f.error = u(rng);
  f.cost = {1.0 / 3, 2.0 / 7};
  f.visible_fraction = 0.9;
  f.message = "a message";
  const Json written = Json::parse(fitRecordJson(r).dump());
  const FitRecord back = fitRecordFromJson(written);
  EXPECT_EQ(back.frame, r.frame);
  EXPECT_EQ(back.frame_time_s, r.frame_time_s);
  EXPECT_EQ(back.redetected, r.redetected);
  EXPECT_EQ(back.init, r.init);
  EXPECT_EQ(back.detection.value_or(cv::Rect()), *r.detection);
  EXPECT_EQ(back.detector, r.detector);
  EXPECT_EQ(back.fit.status, f.status);
  EXPECT_EQ(back.fit.algorithm, f.algorithm);
  EXPECT_EQ(back.fit.p, f.p);  // bit for bit
  EXPECT_EQ(back.fit.lambda, f.lambda);
  EXPECT_EQ(back.fit.shape_camera, f.shape_camera);
  EXPECT_EQ(back.fit.head_pose.pdm_to_camera.R, f.head_pose.pdm_to_camera.R);
  EXPECT_EQ(back.fit.head_pose.pdm_to_camera.t, f.head_pose.pdm_to_camera.t);
  EXPECT_EQ(back.fit.head_pose.yaw, f.head_pose.yaw);
  ASSERT_EQ(back.fit.landmarks.size(), f.landmarks.size());
  for (size_t k = 0; k < f.landmarks.size(); ++k) EXPECT_EQ(back.fit.landmarks[k], f.landmarks[k]);
  EXPECT_EQ(back.fit.level_iterations, f.level_iterations);
  EXPECT_EQ(back.fit.cost, f.cost);
  EXPECT_EQ(back.fit.error, f.error);
  EXPECT_EQ(back.fit.message, f.message);
  EXPECT_EQ(fitRecordJson(back).dump(), written.dump());  // and so written again alike

  // A 2D fit's similarity; a no-face record; what is not a record.
  FitRecord flat = r;
  flat.fit.shape_camera.resize(3, 0);
  flat.fit.similarity = Eigen::Vector4d(0.1 / 3, -0.2 / 7, 100.5, 200.25);
  EXPECT_EQ(fitRecordFromJson(fitRecordJson(flat)).fit.similarity, flat.fit.similarity);
  FitRecord none;
  none.fit.status = FitStatus::kNoFace;
  none.frame = 0;
  EXPECT_EQ(fitRecordFromJson(fitRecordJson(none)).fit.status, FitStatus::kNoFace);
  Json broken = written;
  broken.erase("landmarks");
  EXPECT_THROW(fitRecordFromJson(broken), Error);
  broken = written;
  broken["status"] = "fine";
  EXPECT_THROW(fitRecordFromJson(broken), Error);
}

}  // namespace
}  // namespace aam25d
