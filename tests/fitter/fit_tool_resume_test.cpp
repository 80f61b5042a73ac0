// aam25d-fit on videos that stop before their end: a signal keeps the finished frames as a
// partial run, a kill (at a random frame) loses at most the frame being written, and --resume
// ends with the outputs of an uninterrupted run; live streams (a video opened through a URL);
// and the runs --resume must refuse.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

#include "common/model_file.h"
#include "datasets/landmark_io.h"
#include "fit_fixture.h"
#include "fit_tool_fixture.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using test::Points;
using test::readJson;
using test::runFit;
using test::shellQuoted;

// The clip's length; quick mode (the sanitizer run, where a frame takes a third of a second):
// half of it.
int clipFrames() { return test::quickMode() ? 15 : 30; }

// One clip, its start landmarks and the uninterrupted run's outputs (shared_/ref), made once
// for all the tests' processes beside the fixture model (test::buildOnce), for this build of the
// tool; each test writes its own runs into dir_.
class Resume : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(test::makeScratchDir("fit-tool-resume"));
    const auto tool_time = fs::last_write_time(test::toolPath("aam25d-fit"));
    shared_ = new std::string(
        fs::path(test::fitFixtureModelPath()).parent_path().string() + "/resume-" +
        std::to_string(clipFrames()) + "-" +
        std::to_string(static_cast<uint64_t>(tool_time.time_since_epoch().count())));
    clip_ = new test::Clip{*shared_ + "/clip.avi", {}};
    // The marker is written last: a build that died half way is redone.
    test::buildOnce(*shared_ + ".done", [] {
      fs::remove_all(*shared_);
      fs::create_directories(*shared_);
      const test::Clip clip = test::writeClip(*shared_, clipFrames(), 71);
      test::writeLandmarks(*shared_ + "/clip.pts", test::perturbedLandmarks(clip.truth[0], 72));
      const test::ToolRun run = runFit(args() + " -o " + shellQuoted(*shared_ + "/ref"));
      if (run.code != 0) throw std::runtime_error("the reference run failed:\n" + run.output);
      std::ofstream(*shared_ + ".done") << "done\n";
    });
    reference_ = new Json(readJson(*shared_ + "/ref/clip.json"));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete shared_;
    delete clip_;
    delete reference_;
  }
  static std::string args() {
    return "--init landmarks --quiet --overlay " + shellQuoted(clip_->path);
  }
  static std::vector<std::string> argv(const std::string& out) {
    return {test::toolPath("aam25d-fit"),
            "--model",
            test::fitFixtureModelPath(),
            "--init",
            "landmarks",
            "--quiet",
            "--overlay",
            clip_->path,
            "-o",
            out};
  }

  // Starts the tool into `out` and sends `signal` once its frame log holds `lines` frames;
  // returns the exit status as a shell reports it (0 if it finished first).
  static int stopAfter(const std::string& out, int lines, int signal) {
    return test::signalAfterLogLines(argv(out), out + ".log", out + "/clip.frames.jsonl", lines,
                                     signal);
  }

  // A finished run's outputs against the uninterrupted run's: every frame's landmarks within
  // 1e-6 px, the same statuses, starts and summary counts, a landmark file and an overlay frame
  // per frame, no log or temporary left.
  static void expectLikeTheReference(const std::string& out) {
    const Json j = readJson(out + "/clip.json");
    EXPECT_FALSE(j.contains("partial"));
    ASSERT_EQ(j["frames"].size(), static_cast<size_t>(clipFrames()));
    const Json& ref = *reference_;
    double worst = 0;
    for (int f = 0; f < clipFrames(); ++f) {
      const Json& a = j["frames"][f];
      const Json& b = ref["frames"][f];
      EXPECT_EQ(a["frame"], f);
      for (const char* key : {"status", "init", "redetected", "lost", "iterations"})
        EXPECT_EQ(a[key], b[key]) << key << ", frame " << f;
      const Points pa = test::jsonPoints(a["landmarks"]), pb = test::jsonPoints(b["landmarks"]);
      ASSERT_EQ(pa.size(), pb.size());
      for (size_t k = 0; k < pa.size(); ++k) worst = std::max(worst, (pa[k] - pb[k]).norm());
    }
    EXPECT_LE(worst, 1e-6);
    for (const char* key : {"frames", "converged", "iteration_limit", "diverged", "no_face"})
      EXPECT_EQ(j["summary"][key], ref["summary"][key]) << key;
    EXPECT_EQ(j["run"], ref["run"]);
    EXPECT_FALSE(fs::exists(out + "/clip.frames.jsonl"));
    int pts = 0;
    for (const auto& e : fs::directory_iterator(out + "/clip_pts"))
      pts += e.path().extension() == ".pts";
    EXPECT_EQ(pts, clipFrames());
    cv::VideoCapture overlay(out + "/clip_overlay.mp4");
    int overlay_frames = 0;
    for (cv::Mat frame; overlay.read(frame);) ++overlay_frames;
    EXPECT_EQ(overlay_frames, clipFrames());
    for (const std::string& f : test::filesUnder(out))
      EXPECT_NE(fs::path(f).filename().string()[0], '.') << "temporary file left: " << f;
  }

  static std::string* dir_;
  static std::string* shared_;
  static test::Clip* clip_;
  static Json* reference_;
};

std::string* Resume::dir_ = nullptr;
std::string* Resume::shared_ = nullptr;
test::Clip* Resume::clip_ = nullptr;
Json* Resume::reference_ = nullptr;

// SIGINT and SIGTERM: the tool stops after the current frame and ends by the signal; the
// finished frames stay (the log, their landmark files, the overlay so far), VIDEO.json says
// where and why the run stopped, and --resume completes it.
TEST_F(Resume, SignalKeepsAPartialRunThatResumesToTheUninterruptedOutputs) {
  for (const int signal : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(signal == SIGINT ? "SIGINT" : "SIGTERM");
    const std::string out = *dir_ + "/signal-" + std::to_string(signal);
    const int status = stopAfter(out, 3, signal);
    if (status == 0) {
      std::printf("the run ended before the signal came; nothing to resume\n");
      continue;
    }
    ASSERT_EQ(status, 128 + signal);
    const Json partial = readJson(out + "/clip.json");
    ASSERT_TRUE(partial.contains("partial")) << partial.dump(2);
    const int done = partial["partial"]["frames"].get<int>();
    EXPECT_EQ(partial["partial"]["reason"], signal == SIGINT ? "SIGINT" : "SIGTERM");
    EXPECT_EQ(partial["partial"]["frames_file"], "clip.frames.jsonl");
    EXPECT_EQ(partial["summary"]["frames"], done);
    EXPECT_FALSE(partial.contains("frames"));
    EXPECT_GE(done, 3);
    EXPECT_LT(done, clipFrames());
    EXPECT_EQ(test::completeLines(out + "/clip.frames.jsonl"), done);
    int overlay_frames = 0;
    cv::VideoCapture overlay(out + "/clip_overlay.mp4");
    for (cv::Mat frame; overlay.read(frame);) ++overlay_frames;
    EXPECT_EQ(overlay_frames, done);  // the stopped run's overlay, finalised

    const test::ToolRun resumed = runFit(args() + " --resume -o " + shellQuoted(out));
    ASSERT_EQ(resumed.code, 0) << resumed.output;
    expectLikeTheReference(out);
  }
}

// SIGKILL at a random frame (nothing is finalised: the log's lines up to the kill, the landmark
// files, a temporary overlay), half of the trials with the log's last line torn as a power cut
// would leave it; --resume redoes what was lost.
TEST_F(Resume, KillAtARandomFrameThenResumeGivesTheUninterruptedFrames) {
  std::mt19937 rng(5);
  const int trials = test::quickMode() ? 2 : 5;
  for (int t = 0; t < trials; ++t) {
    const int at = std::uniform_int_distribution<int>(1, clipFrames() - 5)(rng);
    SCOPED_TRACE("trial " + std::to_string(t) + ", killed after frame " + std::to_string(at));
    const std::string out = *dir_ + "/kill-" + std::to_string(t);
    if (stopAfter(out, at, SIGKILL) == 0) {
      std::printf("trial %d: the run ended before the kill\n", t);
      continue;
    }
    const Json state = readJson(out + "/clip.json");
    EXPECT_EQ(state["partial"]["reason"], "running");  // nobody could say otherwise
    const std::string log = out + "/clip.frames.jsonl";
    if (t % 2) fs::resize_file(log, fs::file_size(log) - 100);  // a torn last line
    const test::ToolRun resumed = runFit(args() + " --resume -o " + shellQuoted(out));
    ASSERT_EQ(resumed.code, 0) << resumed.output;
    expectLikeTheReference(out);
  }
}

// Bad resumes are refused before anything is written, naming the file and what differs; the
// partial run stays as it was.
TEST_F(Resume, RefusesRunsItCannotContinue) {
  const std::string out = *dir_ + "/refused";
  ASSERT_EQ(stopAfter(out, 2, SIGTERM), 128 + SIGTERM);
  const std::string before = readJson(out + "/clip.json").dump();
  const auto log_bytes = fs::file_size(out + "/clip.frames.jsonl");
  auto expectRefused = [&](const std::string& extra, const std::string& model, int code,
                           const std::string& message) {
    const test::ToolRun r = runFit(extra + " -o " + shellQuoted(out), model);
    EXPECT_EQ(r.code, code) << extra << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << extra << "\n" << r.output;
    EXPECT_EQ(readJson(out + "/clip.json").dump(), before);
    EXPECT_EQ(fs::file_size(out + "/clip.frames.jsonl"), log_bytes);
  };
  const std::string model = test::fitFixtureModelPath();
  // Other options, another model (same shapes, another default prior weight), another video of
  // the same name.
  expectRefused(args() + " --resume --algorithm sfa", model, 1, "algorithm: ");
  expectRefused(args() + " --resume --max-iterations 7", model, 1, "max_iterations: ");
  Model other = loadModel(model);
  other.prior_weight = other.prior_weight.value_or(0) + 1;
  saveModel(other, *dir_ + "/other.aam25d");
  expectRefused(args() + " --resume", *dir_ + "/other.aam25d", 1, "model_checksum: ");
  fs::create_directories(*dir_ + "/elsewhere");
  test::writeClip(*dir_ + "/elsewhere", 8, 73);
  test::writeLandmarks(*dir_ + "/elsewhere/clip.pts", readPts(*shared_ + "/clip.pts").points);
  expectRefused(
      "--init landmarks --quiet --overlay --resume " + shellQuoted(*dir_ + "/elsewhere/clip.avi"),
      model, 1, "video: ");
  // Nothing to resume: an empty folder, no video at all, a stream; a corrupt log.
  const test::ToolRun empty =
      runFit(args() + " --resume -o " + shellQuoted(*dir_ + "/empty"), model);
  EXPECT_EQ(empty.code, 1) << empty.output;
  EXPECT_NE(empty.output.find("holds no run of this video"), std::string::npos) << empty.output;
  EXPECT_FALSE(fs::exists(*dir_ + "/empty"));
  fs::create_directories(*dir_ + "/images");
  ASSERT_TRUE(
      cv::imwrite(*dir_ + "/images/face.png", cv::Mat(48, 64, CV_8UC3, cv::Scalar(90, 90, 90))));
  const test::ToolRun no_video =
      runFit("--resume " + shellQuoted(*dir_ + "/images") + " -o " + shellQuoted(out));
  EXPECT_EQ(no_video.code, 2) << no_video.output;
  expectRefused("--resume " + shellQuoted("file://" + clip_->path), model, 1, "cannot be resumed");
  {
    std::ofstream corrupt(out + "/clip.frames.jsonl", std::ios::app);
    corrupt << "{not json\n{\"frame\": 99}\n";
  }
  const test::ToolRun bad_log = runFit(args() + " --resume -o " + shellQuoted(out));
  EXPECT_EQ(bad_log.code, 1) << bad_log.output;
  EXPECT_NE(bad_log.output.find("clip.frames.jsonl"), std::string::npos) << bad_log.output;
  EXPECT_NE(bad_log.output.find("corrupt"), std::string::npos) << bad_log.output;
}

// A complete video is left as it is by --resume; a partial run started again without --resume
// is replaced, with a warning.
TEST_F(Resume, CompleteRunsStayAndPartialOnesRestartWithoutResume) {
  const std::string out = *dir_ + "/complete";
  fs::copy(*shared_ + "/ref", out, fs::copy_options::recursive);
  const auto written = fs::last_write_time(out + "/clip.json");
  const test::ToolRun again = runFit(args() + " --resume -o " + shellQuoted(out));
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("already"), std::string::npos) << again.output;
  EXPECT_EQ(fs::last_write_time(out + "/clip.json"), written);

  const std::string partial = *dir_ + "/restart";
  ASSERT_EQ(stopAfter(partial, 2, SIGTERM), 128 + SIGTERM);
  const test::ToolRun fresh = runFit(args() + " -o " + shellQuoted(partial));
  ASSERT_EQ(fresh.code, 0) << fresh.output;
  EXPECT_NE(fresh.output.find("starting over"), std::string::npos) << fresh.output;
  expectLikeTheReference(partial);
}

// A live stream (here the clip opened through a file:// URL, which OpenCV reads as a stream):
// tracked as it comes, with the frame limit, outputs named after the URL's last part; and
// sources that cannot be opened.
TEST_F(Resume, StreamsAreTrackedAsTheyComeUpToTheFrameLimit) {
  const std::string out = *dir_ + "/stream";
  const test::ToolRun run =
      runFit("--init landmarks --quiet --frames 5 " + shellQuoted("file://" + clip_->path) +
             " -o " + shellQuoted(out));
  if (run.code != 0 && run.output.find("cannot open the stream") != std::string::npos)
    GTEST_SKIP() << "this OpenCV opens no file:// URL: " << run.output;
  ASSERT_EQ(run.code, 1) << run.output;  // a stream has no landmark file beside it
  EXPECT_NE(run.output.find("no landmark file"), std::string::npos) << run.output;

  const test::ToolRun tracked =
      runFit("--init detector --detector haar --quiet --frames 5 " +
             shellQuoted("file://" + clip_->path) + " -o " + shellQuoted(out));
  ASSERT_EQ(tracked.code == 0 || tracked.code == 1, true) << tracked.output;
  const Json j = readJson(out + "/clip.json");
  EXPECT_EQ(j["frames"].size(), 5u);
  EXPECT_EQ(j["run"]["video_frames"], -1);
  EXPECT_EQ(j["run"]["frames_limit"], 5);
  EXPECT_EQ(j["video"], "file://" + clip_->path);

  const test::ToolRun missing = runFit("--quiet " + shellQuoted("file:///nonexistent/none.avi") +
                                       " -o " + shellQuoted(*dir_ + "/missing"));
  EXPECT_EQ(missing.code, 1) << missing.output;
  EXPECT_NE(missing.output.find("cannot open the stream"), std::string::npos) << missing.output;
  EXPECT_FALSE(fs::exists(*dir_ + "/missing"));
  const test::ToolRun device =
      runFit("--quiet --input-device 63 -o " + shellQuoted(*dir_ + "/device"));
  EXPECT_EQ(device.code, 1) << device.output;
  EXPECT_NE(device.output.find("device:63"), std::string::npos) << device.output;
}

}  // namespace
}  // namespace aam25d
