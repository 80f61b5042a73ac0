// aam25d-fit --calib RIG --views ...: the fixture's synthetic 2-camera captures (exact rig, the
// generator's true 3D landmarks) fitted in both views at once, from their landmark files and
// from the automatic start; frames in one view only; and the bad inputs of a rig fit refused
// with a message naming the file, nothing written.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <thread>

#include "calib/calibration_io.h"
#include "datasets/model_render.h"
#include "fit_fixture.h"
#include "fit_tool_fixture.h"
#include "fitter/camera_rescale.h"
#include "fitter/fitter.h"
#include "fitter/internal/pose.h"
#include "fitter/tools/fit_options.h"
#include "fitter/tools/fit_session.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using test::readJson;
using test::runFit;
using test::shellQuoted;
using test::ToolRun;

fs::path capture() { return fs::path(test::fitFixtureModelPath()).parent_path() / "cap"; }
std::string rigFile() { return (capture() / "rig_truth.yml").string(); }

// DIR/cam1, DIR/cam2: links to the fixture's captures of faces `first`..`first + count - 1`
// (image and landmark file) in each camera.
std::vector<std::string> viewFolders(const std::string& dir, int first, int count) {
  std::vector<std::string> out;
  for (const char* cam : {"cam1", "cam2"}) {
    const fs::path to = fs::path(dir) / cam;
    fs::create_directories(to);
    for (int i = first; i < first + count; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "face_%03d", i);
      for (const char* ext : {".png", ".pts"})
        fs::create_symlink(capture() / "faces" / cam / (std::string(name) + ext),
                           to / (std::string(name) + ext));
    }
    out.push_back(to.string());
  }
  return out;
}

std::string viewsArgs(const std::vector<std::string>& views) {
  std::string s = "--views";
  for (const std::string& v : views) s += " " + shellQuoted(v);
  return s;
}

// The generator's true 3D landmarks of a face (camera 1's frame, mm) and its 2D ones per camera.
struct Truth {
  Eigen::Matrix3Xd shape;
  std::vector<test::Points> landmarks;
};
Truth truthOf(const std::string& name) {
  std::ifstream in(capture() / "truth.json");
  const Json all = Json::parse(in);
  for (const Json& face : all.at("faces")) {
    if (face.at("name") != name) continue;
    Truth t;
    const Json& X = face.at("landmarks3d_cam1");
    t.shape.resize(3, X.size());
    for (size_t i = 0; i < X.size(); ++i)
      for (int a = 0; a < 3; ++a) t.shape(a, i) = X.at(i).at(a).get<double>();
    for (const Json& cam : face.at("landmarks2d")) t.landmarks.push_back(test::jsonPoints(cam));
    return t;
  }
  ADD_FAILURE() << "no face " << name << " in truth.json";
  return {};
}

double shapeRms(const Json& fitted, const Eigen::Matrix3Xd& truth) {
  double sum = 0;
  for (int i = 0; i < truth.cols(); ++i)
    for (int a = 0; a < 3; ++a) sum += std::pow(fitted.at(i).at(a).get<double>() - truth(a, i), 2);
  return std::sqrt(sum / truth.cols());
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Both views at once against camera 1 alone, from the landmark files: the rig's fit is metric
// (measured: 1.1 mm median absolute over the fixture's 20 faces, one view 23 mm), its camera-2
// landmarks on the truth, every output where the help says.
TEST(FitToolRig, FitsBothViewsAtOnceFromTheLandmarkFiles) {
  const std::string dir = test::makeScratchDir("fit-tool-rig");
  const int faces = test::quickMode() ? 3 : 6;
  const std::vector<std::string> views = viewFolders(dir, 0, faces);
  const ToolRun rig = runFit("--init landmarks --overlay --calib " + shellQuoted(rigFile()) + " " +
                             viewsArgs(views) + " -o " + shellQuoted(dir + "/rig"));
  ASSERT_EQ(rig.code, 0) << rig.output;
  EXPECT_NE(rig.output.find("2 views, " + std::to_string(faces) + " frames"), std::string::npos)
      << rig.output;
  const ToolRun one =
      runFit("--init landmarks " + shellQuoted(views[0]) + " -o " + shellQuoted(dir + "/one"));
  ASSERT_EQ(one.code, 0) << one.output;
  std::vector<double> rig_mm, one_mm, view2_px;
  for (int i = 0; i < faces; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "face_%03d", i);
    const Truth truth = truthOf(name);
    const Json j = readJson(dir + "/rig/" + name + ".json");
    EXPECT_EQ(j.at("start"), "triangulated");
    EXPECT_EQ(j.at("camera").at("source"), rigFile());
    ASSERT_EQ(j.at("views").size(), 2u);
    for (const Json& v : j.at("views")) {
      EXPECT_EQ(v.at("status"), "fitted");
      EXPECT_EQ(v.at("start"), "landmarks");
      EXPECT_EQ(v.at("landmarks").size(), 68u);
      EXPECT_TRUE(v.at("error").is_number());
    }
    EXPECT_NEAR(j.at("size_ratio").get<double>(), 1.0, 0.15);
    rig_mm.push_back(shapeRms(j.at("shape_camera_mm"), truth.shape));
    one_mm.push_back(
        shapeRms(readJson(dir + "/one/" + name + ".json").at("shape_camera_mm"), truth.shape));
    const test::Points view2 = test::jsonPoints(j.at("views").at(1).at("landmarks"));
    view2_px.push_back(pointRms(view2, truth.landmarks[1]));
    for (const char* view : {"view1", "view2"}) {
      EXPECT_TRUE(fs::exists(dir + "/rig/" + view + "/" + name + ".pts")) << view << " " << name;
      const cv::Mat overlay = cv::imread(dir + "/rig/" + view + "/" + name + "_overlay.png");
      EXPECT_EQ(overlay.rows, 768) << view << " " << name;
    }
  }
  std::printf(
      "%d frames: absolute 3D RMS median %.2f mm with both views, %.2f mm camera 1 "
      "alone; camera 2's landmarks %.2f px from the truth\n",
      faces, median(rig_mm), median(one_mm), median(view2_px));
  EXPECT_LT(median(rig_mm), 2.5);
  EXPECT_GT(median(one_mm), 3 * median(rig_mm));
  EXPECT_LT(median(view2_px), 2.5);
}

// The default (automatic) start; a frame in one view only is named in a warning and skipped.
TEST(FitToolRig, AutomaticStartAndAFrameInOneViewOnly) {
  const std::string dir = test::makeScratchDir("fit-tool-rig-auto");
  const std::vector<std::string> views = viewFolders(dir, 4, test::quickMode() ? 2 : 4);
  fs::remove(fs::path(views[1]) / "face_004.png");
  const ToolRun run = runFit("--calib " + shellQuoted(rigFile()) + " " + viewsArgs(views) + " -o " +
                             shellQuoted(dir + "/out"));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("face_004.png': no frame 4 in any other folder; skipped"),
            std::string::npos)
      << run.output;
  EXPECT_FALSE(fs::exists(dir + "/out/face_004.json"));
  const Json j = readJson(dir + "/out/face_005.json");
  ASSERT_EQ(j.at("views").size(), 2u);
  for (const Json& v : j.at("views")) {
    EXPECT_TRUE(v.at("start") == "dlib" || v.at("start") == "detector") << v.dump();
    EXPECT_TRUE(v.contains("view_fit")) << v.dump();
  }
  EXPECT_LT(shapeRms(j.at("shape_camera_mm"), truthOf("face_005").shape), 5.0);
}

// A rig's synchronised videos: DIR/cam1.avi and DIR/cam2.avi (MJPG), `frames` frames of one
// fixture instance turning and drifting as writeClip's, each seen through its camera; cam1.pts and
// cam2.pts beside them start frame 0 (2.5 px from the truth). Returns the true 3D shape per frame.
std::vector<Eigen::Matrix3Xd> writeRigClips(const std::string& dir, int frames, unsigned seed) {
  const Model& model = test::fitFixtureModel();
  const Rig rig = readRig(rigFile());
  std::mt19937 rng(seed);
  const ModelInstance base = test::randomInstance(model, rng, 0.4, 0.4, 0.0);
  std::vector<Eigen::Matrix3Xd> shapes;
  for (int k = 0; k < 2; ++k) {
    const Model seen = withView(model, rig.cameras[k], rig.poses[k]);
    const std::string name = dir + "/cam" + std::to_string(k + 1);
    cv::VideoWriter writer(name + ".avi", cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10,
                           cv::Size(seen.camera.width, seen.camera.height));
    EXPECT_TRUE(writer.isOpened());
    writer.set(cv::VIDEOWRITER_PROP_QUALITY, 100);
    for (int f = 0; f < frames; ++f) {
      const ModelInstance inst = test::clipInstance(model, base, f, frames);
      if (k == 0) shapes.push_back(describeFit(model, inst.p, inst.pose).shape_camera);
      ModelInstance in_view = inst;
      in_view.pose = rig.poses[k] * inst.pose;
      if (f == 0)
        test::writeLandmarks(name + ".pts",
                             test::perturbedLandmarks(instanceLandmarks(seen, in_view), seed + k));
      writer.write(test::renderForTest(seen, in_view, seed + 10 * f + k));
    }
  }
  return shapes;
}

// Two synchronised videos tracked at once: frame 0 from the landmark files, every later frame
// from the previous one; one VIDEO.json of every frame, no log left, the views' landmarks per
// frame; the metric shape on the truth.
TEST(FitToolRig, TracksSynchronisedVideos) {
  const std::string dir = test::makeScratchDir("fit-tool-rig-video");
  const int frames = test::quickMode() ? 4 : 8;
  const std::vector<Eigen::Matrix3Xd> truth = writeRigClips(dir, frames, 61);
  const ToolRun run = runFit("--init landmarks --overlay --calib " + shellQuoted(rigFile()) +
                             " --views " + shellQuoted(dir + "/cam1.avi") + " " +
                             shellQuoted(dir + "/cam2.avi") + " -o " + shellQuoted(dir + "/out"));
  ASSERT_EQ(run.code, 0) << run.output;
  const Json j = readJson(dir + "/out/cam1.json");
  ASSERT_EQ(j.at("frames").size(), static_cast<size_t>(frames)) << run.output;
  EXPECT_FALSE(fs::exists(dir + "/out/cam1.frames.jsonl"));
  EXPECT_EQ(j.at("summary").at("frames"), frames);
  std::vector<double> mm;
  for (int f = 0; f < frames; ++f) {
    const Json& r = j.at("frames").at(f);
    EXPECT_EQ(r.at("frame"), f);
    EXPECT_EQ(r.at("start"), f == 0 ? "triangulated" : "tracked") << f;
    EXPECT_FALSE(r.at("lost").get<bool>()) << f;
    ASSERT_EQ(r.at("views").size(), 2u);
    mm.push_back(shapeRms(r.at("shape_camera_mm"), truth[f]));
    char name[32];
    std::snprintf(name, sizeof name, "cam1_%06d.pts", f);
    for (const char* view : {"view1", "view2"})
      EXPECT_TRUE(fs::exists(dir + "/out/" + view + "/" + name)) << view << " " << name;
  }
  for (const char* view : {"view1", "view2"})
    EXPECT_TRUE(fs::exists(dir + "/out/" + view + "/cam1_overlay.mp4")) << view;
  std::printf("%d tracked rig frames: absolute 3D RMS median %.2f mm, worst %.2f mm\n", frames,
              median(mm), *std::max_element(mm.begin(), mm.end()));
  EXPECT_LT(median(mm), 1.0);
  EXPECT_LT(*std::max_element(mm.begin(), mm.end()), 2.0);
  // --frames stops a rig's videos too.
  const ToolRun two = runFit("--init landmarks --frames 2 --calib " + shellQuoted(rigFile()) +
                             " --views " + shellQuoted(dir + "/cam1.avi") + " " +
                             shellQuoted(dir + "/cam2.avi") + " -o " + shellQuoted(dir + "/two"));
  ASSERT_EQ(two.code, 0) << two.output;
  EXPECT_EQ(readJson(dir + "/two/cam1.json").at("frames").size(), 2u);
}

// A rig's videos stopped part way resume to the uninterrupted run's outputs, as a one-view
// video's do (the same run lifecycle, fitter/tools/video_run.h): SIGTERM (a partial run that
// says so) and SIGKILL at a random frame with the log's last line torn, each continued with
// --resume; the frames' records, every view's landmarks and the counts as the uninterrupted
// run's, no log or temporary left; a resume with other options is refused.
TEST(FitToolRig, AStoppedRigVideoResumesToTheUninterruptedOutputs) {
  const std::string dir = test::makeScratchDir("fit-tool-rig-resume");
  const int frames = test::quickMode() ? 6 : 10;
  writeRigClips(dir, frames, 67);
  const std::string views =
      " --views " + shellQuoted(dir + "/cam1.avi") + " " + shellQuoted(dir + "/cam2.avi");
  const std::string args = "--init landmarks --quiet --calib " + shellQuoted(rigFile()) + views;
  const ToolRun ref = runFit(args + " -o " + shellQuoted(dir + "/ref"));
  ASSERT_EQ(ref.code, 0) << ref.output;
  const Json reference = readJson(dir + "/ref/cam1.json");
  ASSERT_EQ(reference.at("frames").size(), static_cast<size_t>(frames));

  auto stopAfter = [&](const std::string& out, int lines, int signal) {
    return test::signalAfterLogLines(
        {test::toolPath("aam25d-fit"), "--model", test::fitFixtureModelPath(), "--init",
         "landmarks", "--quiet", "--calib", rigFile(), "--views", dir + "/cam1.avi",
         dir + "/cam2.avi", "-o", out},
        out + ".log", out + "/cam1.frames.jsonl", lines, signal);
  };

  auto expectLikeTheReference = [&](const std::string& out) {
    const Json j = readJson(out + "/cam1.json");
    EXPECT_FALSE(j.contains("partial"));
    ASSERT_EQ(j.at("frames").size(), static_cast<size_t>(frames));
    double worst = 0;
    for (int f = 0; f < frames; ++f) {
      const Json& a = j["frames"][f];
      const Json& b = reference["frames"][f];
      for (const char* key : {"frame", "status", "start", "redetected", "lost", "iterations"})
        EXPECT_EQ(a[key], b[key]) << key << ", frame " << f;
      for (size_t k = 0; k < 2; ++k) {
        const test::Points pa = test::jsonPoints(a["views"][k]["landmarks"]);
        const test::Points pb = test::jsonPoints(b["views"][k]["landmarks"]);
        ASSERT_EQ(pa.size(), pb.size());
        for (size_t i = 0; i < pa.size(); ++i) worst = std::max(worst, (pa[i] - pb[i]).norm());
      }
    }
    EXPECT_LE(worst, 1e-6);
    for (const char* key : {"frames", "converged", "iteration_limit", "diverged", "no_face"})
      EXPECT_EQ(j["summary"][key], reference["summary"][key]) << key;
    EXPECT_EQ(j["run"], reference["run"]);
    EXPECT_FALSE(fs::exists(out + "/cam1.frames.jsonl"));
    for (const char* view : {"view1", "view2"}) {
      int pts = 0;
      for (const auto& e : fs::directory_iterator(out + "/" + view))
        pts += e.path().extension() == ".pts";
      EXPECT_EQ(pts, frames) << view;
    }
    for (const std::string& f : test::filesUnder(out))
      EXPECT_NE(fs::path(f).filename().string()[0], '.') << "temporary file left: " << f;
  };

  // SIGTERM: stopped after the current frame, the partial run says where.
  const std::string term = dir + "/term";
  const int status = stopAfter(term, 2, SIGTERM);
  if (status == 0) {
    std::printf("the run ended before the signal came\n");
  } else {
    ASSERT_EQ(status, 128 + SIGTERM);
    const Json partial = readJson(term + "/cam1.json");
    ASSERT_TRUE(partial.contains("partial")) << partial.dump(2);
    EXPECT_EQ(partial["partial"]["reason"], "SIGTERM");
    EXPECT_GE(partial["partial"]["frames"].get<int>(), 2);
    // Other options than the stopped run's: refused, the partial run left as it was.
    const ToolRun other = runFit(args + " --resume --max-iterations 7 -o " + shellQuoted(term));
    EXPECT_EQ(other.code, 1) << other.output;
    EXPECT_NE(other.output.find("max_iterations: "), std::string::npos) << other.output;
    const ToolRun resumed = runFit(args + " --resume -o " + shellQuoted(term));
    ASSERT_EQ(resumed.code, 0) << resumed.output;
    expectLikeTheReference(term);
  }
  // SIGKILL at a random frame, the log's last line torn as a power cut leaves it.
  std::mt19937 rng(9);
  const std::string kill = dir + "/kill";
  if (stopAfter(kill, std::uniform_int_distribution<int>(1, frames - 3)(rng), SIGKILL) != 0) {
    const std::string log = kill + "/cam1.frames.jsonl";
    fs::resize_file(log, fs::file_size(log) - 50);
    const ToolRun resumed = runFit(args + " --resume -o " + shellQuoted(kill));
    ASSERT_EQ(resumed.code, 0) << resumed.output;
    expectLikeTheReference(kill);
  }
  // Image folders are fitted again, not resumed.
  const std::vector<std::string> folders = viewFolders(dir + "/folders", 0, 2);
  const ToolRun folder = runFit("--resume --calib " + shellQuoted(rigFile()) + " " +
                                viewsArgs(folders) + " -o " + shellQuoted(dir + "/folder-out"));
  EXPECT_EQ(folder.code, 2) << folder.output;
  EXPECT_NE(folder.output.find("image folders"), std::string::npos) << folder.output;
  fs::remove_all(dir);
}

// aam25d-batch's rig task (FitSession::fitRig): a rig's videos killed part way continue to the
// uninterrupted run's frames, a finished run is left as it is, a run of other options is
// replaced, and image folders are fitted afresh (never refused as --resume refuses them).
TEST(FitToolRig, ASessionContinuesAKilledRigVideoAndFitsFoldersAfresh) {
  const std::string dir = test::makeScratchDir("fit-tool-rig-session");
  const int frames = test::quickMode() ? 5 : 8;
  writeRigClips(dir, frames, 71);
  const std::vector<std::string> videos = {dir + "/cam1.avi", dir + "/cam2.avi"};
  FitSession session(parseSessionOptions({"--model", test::fitFixtureModelPath(), "-o",
                                          dir + "/unused", "--init", "landmarks", "--quiet"}));
  Summary whole;
  session.fitRig(rigFile(), videos, dir + "/ref", &whole);
  EXPECT_EQ(whole.records(), frames);
  EXPECT_EQ(whole.videos, 1);
  EXPECT_EQ(whole.inputs, 1);
  const Json reference = readJson(dir + "/ref/cam1.json");
  ASSERT_EQ(reference.at("frames").size(), static_cast<size_t>(frames));

  auto framesLike = [&](const Json& j) {
    ASSERT_FALSE(j.contains("partial"));
    ASSERT_EQ(j.at("frames").size(), static_cast<size_t>(frames));
    for (int f = 0; f < frames; ++f)
      for (size_t k = 0; k < 2; ++k) {
        const test::Points a = test::jsonPoints(j["frames"][f]["views"][k]["landmarks"]);
        const test::Points b = test::jsonPoints(reference["frames"][f]["views"][k]["landmarks"]);
        ASSERT_EQ(a.size(), b.size());
        for (size_t i = 0; i < a.size(); ++i) EXPECT_LE((a[i] - b[i]).norm(), 1e-6) << f;
      }
  };
  // Killed at frame 2 of aam25d-fit's run of the same options: continued, not restarted.
  const std::string kill = dir + "/kill";
  const int status = test::signalAfterLogLines(
      {test::toolPath("aam25d-fit"), "--model", test::fitFixtureModelPath(), "--init", "landmarks",
       "--quiet", "--calib", rigFile(), "--views", videos[0], videos[1], "-o", kill},
      kill + ".log", kill + "/cam1.frames.jsonl", 2, SIGKILL);
  if (status != 0) {
    Summary continued;
    session.fitRig(rigFile(), videos, kill, &continued);
    EXPECT_EQ(continued.records(), frames);
    framesLike(readJson(kill + "/cam1.json"));
  } else {
    std::printf("the run ended before the signal came\n");
  }
  // Finished: left as it is.
  const auto written = fs::last_write_time(dir + "/ref/cam1.json");
  Summary again;
  session.fitRig(rigFile(), videos, dir + "/ref", &again);
  EXPECT_EQ(again.records(), frames);
  EXPECT_EQ(fs::last_write_time(dir + "/ref/cam1.json"), written);
  // A run of other options in the folder: replaced by this session's.
  const ToolRun other = runFit("--init landmarks --quiet --max-iterations 3 --frames 2 --calib " +
                               shellQuoted(rigFile()) + " --views " + shellQuoted(videos[0]) + " " +
                               shellQuoted(videos[1]) + " -o " + shellQuoted(dir + "/other"));
  ASSERT_EQ(other.code, 0) << other.output;
  Summary replaced;
  session.fitRig(rigFile(), videos, dir + "/other", &replaced);
  framesLike(readJson(dir + "/other/cam1.json"));
  // Image folders: fitted afresh, a record per frame.
  const std::vector<std::string> folders = viewFolders(dir + "/folders", 0, 3);
  Summary folder;
  session.fitRig(rigFile(), folders, dir + "/folder-out", &folder);
  EXPECT_EQ(folder.records(), 3);
  EXPECT_EQ(folder.videos, 0);
  EXPECT_TRUE(fs::exists(dir + "/folder-out/face_000.json"));
  fs::remove_all(dir);
}

// A copy of the fixture's rig with `edit` applied.
std::string editedRig(const std::string& path, const std::function<void(Rig&)>& edit) {
  Rig rig = readRig(rigFile());
  edit(rig);
  writeRig(path, rig);
  return path;
}

TEST(FitToolRig, RefusesBadRigInput) {
  const std::string dir = test::makeScratchDir("fit-tool-rig-bad");
  const std::vector<std::string> views = viewFolders(dir, 0, 2);
  const std::string out = " -o " + shellQuoted(dir + "/out");
  const std::string calib = "--calib " + shellQuoted(rigFile()) + " ";
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const std::string other = dir + "/other";
  fs::create_directories(other);
  fs::create_symlink(capture() / "faces/cam2/face_010.png", fs::path(other) / "face_010.png");
  const std::string wider = editedRig(dir + "/wider.yml", [](Rig& r) {
    r.cameras[0].K(0, 0) *= 1.1;
    r.cameras[0].K(1, 1) *= 1.1;
  });
  const std::string smaller = editedRig(dir + "/smaller.yml", [](Rig& r) {
    r.cameras[0].width = 640;
    r.cameras[0].height = 480;
  });
  for (const Case& c : std::vector<Case>{
           {calib + "--views " + shellQuoted(views[0]) + out, 2, "at least two cameras"},
           {"--views " + shellQuoted(views[0]) + " " + shellQuoted(views[1]) + out, 2, "--calib"},
           {calib + out, 2, "--views"},
           {calib + viewsArgs(views) + " --camera " + shellQuoted(rigFile()) + out, 2, "--camera"},
           {calib + viewsArgs({views[0], views[1], views[1]}) + out, 1,
            "holds 2 cameras but 3 views"},
           {calib + viewsArgs({views[0], other}) + out, 1, "share no frame number"},
           {calib + viewsArgs({views[0], dir + "/missing"}) + out, 1, dir + "/missing"},
           {calib + viewsArgs({views[0], (capture() / "faces/cam2/face_000.png").string()}) + out,
            2, "not both"},
           {calib + viewsArgs({views[0], "-"}) + out, 2, "at least two cameras"},
           {"--calib " + shellQuoted(dir + "/none.yml") + " " + viewsArgs(views) + out, 1,
            dir + "/none.yml"},
           {"--calib " + shellQuoted(wider) + " " + viewsArgs(views) + out, 1,
            "not the rig the model was built with"},
           {"--calib " + shellQuoted(smaller) + " " + viewsArgs(views) + out, 1,
            "camera 1 is 640x480"}}) {
    const ToolRun run = runFit(c.args);
    EXPECT_EQ(run.code, c.code) << c.args << "\n" << run.output;
    EXPECT_NE(run.output.find(c.message), std::string::npos) << c.args << "\n" << run.output;
    EXPECT_FALSE(fs::exists(dir + "/out")) << c.args;
  }
}

}  // namespace
}  // namespace aam25d
