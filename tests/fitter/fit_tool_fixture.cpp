#include "fit_tool_fixture.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/videoio.hpp>
#include <random>
#include <thread>

#include "common/camera.h"
#include "datasets/landmark_io.h"
#include "fitter/internal/pose.h"
#include "test_data.h"

namespace aam25d::test {

namespace fs = std::filesystem;
using Json = nlohmann::json;

ToolRun runFit(const std::string& args, const std::string& model) {
  ToolRun r;
  r.code = runCommand(
      shellQuoted(toolPath("aam25d-fit")) + " --model " + shellQuoted(model) + " " + args,
      &r.output);
  return r;
}

Points perturbedLandmarks(const Points& truth, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1.0);
  Points out = truth;
  for (Eigen::Vector2d& p : out) p += Eigen::Vector2d(1.5 + g(rng), -1.5 + g(rng));
  return out;
}

void writeLandmarks(const std::string& path, const Points& points) {
  Landmarks2D l;
  l.points = points;
  l.scheme = "ibug68";
  writePts(path, l);
}

Json readJson(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  Json j;
  if (in) in >> j;
  return j;
}

Points jsonPoints(const Json& j) {
  Points p;
  for (const Json& xy : j) p.emplace_back(xy.at(0).get<double>(), xy.at(1).get<double>());
  return p;
}

std::vector<std::string> filesUnder(const std::string& dir) {
  std::vector<std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path().string());
  return files;
}

ModelInstance clipInstance(const Model& model, const ModelInstance& base, int frame, int frames) {
  ModelInstance inst = base;
  const double yaw = (-4.0 + 8.0 * frame / (frames - 1)) * M_PI / 180;
  inst.pose = model.base_pose * RigidTransform{rotationFromVector(Eigen::Vector3d(0, yaw, 0)),
                                               Eigen::Vector3d(1.5 * frame, 0.5 * frame, 0)};
  return inst;
}

Clip writeClip(const std::string& dir, int frames, unsigned seed) {
  const Model& model = fitFixtureModel();
  std::mt19937 rng(seed);
  const ModelInstance base = randomInstance(model, rng, 0.4, 0.4, 0.0);
  Clip clip;
  clip.path = dir + "/clip.avi";
  cv::VideoWriter writer(clip.path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10,
                         cv::Size(model.camera.width, model.camera.height));
  EXPECT_TRUE(writer.isOpened());
  writer.set(cv::VIDEOWRITER_PROP_QUALITY, 100);
  for (int f = 0; f < frames; ++f) {
    const ModelInstance inst = clipInstance(model, base, f, frames);
    clip.truth.push_back(instanceLandmarks(model, inst));
    writer.write(renderForTest(model, inst, seed + f));
  }
  writer.release();
  return clip;
}

int completeLines(const std::string& path) {
  std::ifstream in(path);
  int n = 0;
  std::string line;
  while (std::getline(in, line)) n += !in.eof();
  return n;
}

int signalAfterLogLines(const std::vector<std::string>& argv, const std::string& process_log,
                        const std::string& frame_log, int lines, int signal) {
  const int pid = startProcess(argv, process_log);
  for (const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(300);
       std::chrono::steady_clock::now() < deadline;) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid)
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (completeLines(frame_log) >= lines) {
      ::kill(pid, signal);
      return waitStatus(pid);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ::kill(pid, SIGKILL);
  return waitStatus(pid);
}

}  // namespace aam25d::test
