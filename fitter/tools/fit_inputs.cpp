#include "fitter/tools/fit_inputs.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <set>
#include <string>

#include "common/error.h"
#include "common/text_case.h"
#include "datasets/image_folder.h"
#include "datasets/landmark_io.h"
#include "fitter/initial_estimate.h"

namespace aam25d {

namespace fs = std::filesystem;

namespace {

// A URL OpenCV's video back ends open (rtsp://, http://, file://...).
bool isStreamUrl(const std::string& arg) { return arg.find("://") != std::string::npos; }

// A stream's output name: the URL's last path part without its extension ("stream" if none),
// in characters safe for a file name.
std::string streamStem(const std::string& url) {
  std::string last = url.substr(url.find("://") + 3);
  while (!last.empty() && last.back() == '/') last.pop_back();
  if (const size_t slash = last.rfind('/'); slash != std::string::npos)
    last = last.substr(slash + 1);
  last = last.substr(0, last.find_first_of("?#"));
  std::string stem = fs::path(last).stem().string();
  for (char& c : stem)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  return stem.empty() ? "stream" : stem;
}

std::string lowerExtension(const std::string& path) {
  return lowerCase(fs::path(path).extension().string());
}

bool isVideoExtension(const std::string& ext) {
  for (const char* e : {".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v"})
    if (ext == e) return true;
  return false;
}

bool isImageExtension(const std::string& ext) {
  for (const char* e : {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".ppm", ".pgm"})
    if (ext == e) return true;
  return false;
}

// Probing a file that is not a video makes OpenCV's video back ends complain on stderr; the
// tool says what is wrong itself.
class QuietVideoBackends {
 public:
  QuietVideoBackends()
      : previous_(cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT)) {}
  ~QuietVideoBackends() { cv::utils::logging::setLogLevel(previous_); }

 private:
  cv::utils::logging::LogLevel previous_;
};

bool opensAsVideo(const std::string& path) {
  const QuietVideoBackends quiet;
  cv::VideoCapture cap;
  try {
    if (!cap.open(path)) return false;
    cv::Mat frame;
    return cap.read(frame) && !frame.empty();
  } catch (const cv::Exception&) {
    return false;
  }
}

}  // namespace

// Opens a video input: a file, a stream URL, a device file or a device index. Streams and
// devices go to the back ends made for them (FFmpeg, then GStreamer, for URLs; V4L2 for
// cameras) rather than through every back end OpenCV has: probing the others (FireWire's
// enumerates the USB bus, and leaks doing so) finds nothing they would not.
bool openCapture(const Input& in, cv::VideoCapture* cap) {
  const QuietVideoBackends quiet;
  try {
    if (in.device >= 0) return cap->open(in.device, cv::CAP_V4L2);
    if (!in.stream) return cap->open(in.path);
    if (isStreamUrl(in.path))
      return cap->open(in.path, cv::CAP_FFMPEG) || cap->open(in.path, cv::CAP_GSTREAMER);
    return cap->open(in.path, cv::CAP_V4L2);  // a device file such as /dev/video0
  } catch (const cv::Exception&) {
    return false;
  }
}

// Folders expand to their images; every file is classified (image or video) or refused.
std::vector<Input> expandInputs(const std::vector<std::string>& args,
                                const std::vector<int>& devices) {
  std::vector<Input> inputs;
  for (const std::string& a : args) {
    std::error_code ec;
    if (isStreamUrl(a)) {  // opened (and refused if it cannot be) when its turn comes
      Input in{a, true, true, -1, streamStem(a), {}};
      inputs.push_back(in);
      continue;
    }
    if (!fs::exists(a, ec)) throw Error(a, "no such file or folder");
    if (fs::is_character_file(a, ec)) {  // a v4l2 device such as /dev/video0
      inputs.push_back(Input{a, true, true, -1, fs::path(a).filename().string(), {}});
      continue;
    }
    if (fs::is_directory(a, ec)) {
      for (const std::string& image : listImages(a))
        inputs.push_back(Input{image, false, false, -1, fs::path(image).stem().string(), {}});
      continue;
    }
    const std::string ext = lowerExtension(a);
    bool video = false;
    if (isVideoExtension(ext)) {
      video = true;
    } else if (isImageExtension(ext)) {
      video = false;
    } else {
      bool image_reader = false;
      try {
        image_reader = cv::haveImageReader(a);
      } catch (const cv::Exception&) {
      }
      if (image_reader)
        video = false;
      else if (opensAsVideo(a))
        video = true;
      else
        throw Error(a, "neither an image nor a video OpenCV can open");
    }
    inputs.push_back(Input{a, video, false, -1, fs::path(a).stem().string(), {}});
  }
  for (const int d : devices)
    inputs.push_back(
        Input{"device:" + std::to_string(d), true, true, d, "device" + std::to_string(d), {}});
  return inputs;
}

// Two inputs with the same stem would write the same outputs; an output must never replace an
// input's own landmark file (OUT = the input folder).
void checkOutputNames(const std::vector<Input>& inputs, const std::string& out_dir) {
  std::map<std::string, std::string> owner;
  for (const Input& in : inputs) {
    const auto [it, fresh] = owner.emplace(in.stem, in.path);
    if (!fresh)
      throw Error(in.path, "its outputs would overwrite those of '" + it->second +
                               "' (same name stem '" + in.stem +
                               "'); fit them in separate runs or into separate -o folders");
    const std::optional<std::string> landmarks = findLandmarkFile(in.path);
    if (!landmarks) continue;
    for (const char* ext : {".pts", ".json"}) {
      const fs::path target = fs::path(out_dir) / (in.stem + ext);
      std::error_code ec;
      if (fs::exists(target, ec) && fs::equivalent(target, *landmarks, ec))
        throw Error(out_dir, "writing " + target.string() +
                                 " would replace the landmark file of '" + in.path +
                                 "'; choose another -o folder");
    }
  }
}

// --init landmarks: every input's landmark file, read up front so that a missing or wrong one
// stops the run before anything is written.
void readStartLandmarks(std::vector<Input>& inputs, int vertex_count) {
  for (Input& in : inputs) {
    const std::optional<std::string> file = findLandmarkFile(in.path);
    if (!file)
      throw Error(in.path, "--init landmarks: no landmark file beside it (" + in.stem +
                               ".pts, .json, .dat or .asf)");
    in.landmarks = readLandmarks(*file, vertex_count);
    in.landmarks.source = *file;
  }
}

InitialEstimate landmarkStart(const Model& model, const Input& in) {
  try {
    return initialEstimateFromLandmarks(model, in.landmarks.points);
  } catch (const Error& e) {
    throw Error(in.landmarks.source, e.what());
  }
}

}  // namespace aam25d
