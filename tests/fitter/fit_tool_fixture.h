#pragma once
// Helpers of the aam25d-fit end-to-end tests: running the tool on the fixture model, landmark
// files with a known start error, a rendered video clip with its true landmarks, reading the
// outputs back.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fit_fixture.h"

namespace aam25d::test {

using Points = std::vector<Eigen::Vector2d>;

struct ToolRun {
  int code = -1;
  std::string output;  // stdout and stderr
};

// aam25d-fit --model MODEL ARGS (ARGS already quoted for /bin/sh).
ToolRun runFit(const std::string& args, const std::string& model = fitFixtureModelPath());

// The truth moved by a common shift of (1.5, -1.5) px and N(0, 1 px) per coordinate: an RMS
// start error of about 2.5 px.
Points perturbedLandmarks(const Points& truth, unsigned seed);
void writeLandmarks(const std::string& path, const Points& points);  // iBUG .pts

nlohmann::json readJson(const std::string& path);  // a failed expectation when unreadable
Points jsonPoints(const nlohmann::json& j);        // [[x, y], ...]
// Files (at any depth) under `dir`; none when it does not exist.
std::vector<std::string> filesUnder(const std::string& dir);

// The complete lines (ending in a newline) of a file; 0 when it does not exist.
int completeLines(const std::string& path);

// Starts `argv` (its output to `process_log`) and sends it `signal` once the frame log
// `frame_log` holds `lines` complete lines; the exit status as a shell reports it (0 when the
// process finished first; SIGKILL after 300 s without that many lines).
int signalAfterLogLines(const std::vector<std::string>& argv, const std::string& process_log,
                        const std::string& frame_log, int lines, int signal);

// Frame `frame` of a clip of `frames`: `base` turning from -4 to +4 degrees of yaw and drifting
// sideways (1.5 and 0.5 mm per frame) from the model's base pose.
ModelInstance clipInstance(const Model& model, const ModelInstance& base, int frame, int frames);

// DIR/clip.avi (MJPG, 10 fps): `frames` frames of one fixture instance turning from -4 to +4
// degrees of yaw and drifting sideways, with each frame's true landmarks.
struct Clip {
  std::string path;
  std::vector<Points> truth;
};
Clip writeClip(const std::string& dir, int frames, unsigned seed);

}  // namespace aam25d::test
