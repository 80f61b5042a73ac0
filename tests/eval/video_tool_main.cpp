// aam25d-eval-video-tool: the small video and image chores of the tracking experiment
// (scripts/eval/exp6_tracking.sh), so that the driver needs neither ffmpeg nor Python's cv2:
//
//   info VIDEO                  prints "WIDTH HEIGHT FRAMES FPS" (frames counted by decoding)
//   frames VIDEO DIR STEP [MAX] every STEP-th frame below MAX as DIR/<stem>_NNNNNN.png
//   clip VIDEO OUT N            the first N frames re-encoded as MJPG (quality 100)
//   letterbox IN OUT W H        IN scaled to fit WxH (INTER_AREA), centred, black borders
//
// Frame numbers are 0-based decode order, as aam25d-fit numbers a video's frames. Outputs are
// written to a temporary name and renamed into place.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const char* const kUsage =
    "usage: aam25d-eval-video-tool info VIDEO\n"
    "       aam25d-eval-video-tool frames VIDEO DIR STEP [MAX]\n"
    "       aam25d-eval-video-tool clip VIDEO OUT.avi N\n"
    "       aam25d-eval-video-tool repeat VIDEO OUT.avi|OUT.mp4 K\n"
    "       aam25d-eval-video-tool letterbox IN OUT W H\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int parsePositive(const std::string& what, const std::string& text) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || v <= 0 || v > (1L << 30))
    throw UsageError(what + " expects a positive integer, got '" + text + "'");
  return static_cast<int>(v);
}

cv::VideoCapture openVideo(const std::string& path) {
  if (!fs::exists(path)) throw std::runtime_error(path + ": no such file");
  cv::VideoCapture cap(path);
  if (!cap.isOpened()) throw std::runtime_error(path + ": OpenCV cannot open it as a video");
  return cap;
}

// Writes through a temporary file beside `path` (same extension, so OpenCV picks the codec).
void writeImage(const std::string& path, const cv::Mat& image) {
  const fs::path p(path);
  const fs::path tmp = p.parent_path() / (".tmp_" + p.filename().string());
  if (!cv::imwrite(tmp.string(), image)) throw std::runtime_error(path + ": cannot write");
  fs::rename(tmp, p);
}

int info(const std::string& video) {
  cv::VideoCapture cap = openVideo(video);
  cv::Mat f, first;
  int n = 0;
  while (cap.read(f) && !f.empty()) {
    if (n == 0) first = f.clone();
    ++n;
  }
  if (n == 0) throw std::runtime_error(video + ": no frame could be decoded");
  std::printf("%d %d %d %.3f\n", first.cols, first.rows, n, cap.get(cv::CAP_PROP_FPS));
  return 0;
}

int frames(const std::string& video, const std::string& dir, int step, int max) {
  cv::VideoCapture cap = openVideo(video);
  fs::create_directories(dir);
  const std::string stem = fs::path(video).stem().string();
  cv::Mat f;
  int i = 0, written = 0;
  for (; i < max && cap.read(f) && !f.empty(); ++i) {
    if (i % step) continue;
    char name[64];
    std::snprintf(name, sizeof name, "_%06d.png", i);
    writeImage((fs::path(dir) / (stem + name)).string(), f);
    ++written;
  }
  std::printf("%d frames read, %d written to %s\n", i, written, dir.c_str());
  if (written == 0) throw std::runtime_error(video + ": no frame written");
  return 0;
}

// The first n frames of `video`, `times` times one after the other (a long video made of a short
// one): MJPG at full quality, or mp4v for an .mp4 (smaller, for long ones).
int clip(const std::string& video, const std::string& out, int n, int times = 1) {
  const fs::path p(out);
  const fs::path tmp = p.parent_path() / (".tmp_" + p.filename().string());
  const bool mp4 = p.extension() == ".mp4";
  cv::VideoWriter w;
  cv::Mat f;
  int written = 0;
  for (int t = 0; t < times; ++t) {
    cv::VideoCapture cap = openVideo(video);
    const double fps = cap.get(cv::CAP_PROP_FPS);
    int i = 0;
    for (; i < n && cap.read(f) && !f.empty(); ++i, ++written) {
      if (!w.isOpened()) {
        w.open(tmp.string(),
               mp4 ? cv::VideoWriter::fourcc('m', 'p', '4', 'v')
                   : cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
               fps > 0 ? fps : 25, f.size());
        if (!w.isOpened()) throw std::runtime_error(out + ": cannot open a video writer");
        if (!mp4) w.set(cv::VIDEOWRITER_PROP_QUALITY, 100);
      }
      w.write(f);
    }
    if (i == 0) throw std::runtime_error(video + ": no frame could be decoded");
  }
  w.release();
  fs::rename(tmp, p);
  std::printf("%d frames written to %s\n", written, out.c_str());
  return 0;
}

int letterbox(const std::string& in_path, const std::string& out, int W, int H) {
  const cv::Mat in = cv::imread(in_path, cv::IMREAD_COLOR);
  if (in.empty()) throw std::runtime_error(in_path + ": cannot read the image");
  const double s = std::min(double(W) / in.cols, double(H) / in.rows);
  const int w = int(std::lround(in.cols * s)), h = int(std::lround(in.rows * s));
  cv::Mat small, result;
  cv::resize(in, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  cv::copyMakeBorder(small, result, (H - h) / 2, H - h - (H - h) / 2, (W - w) / 2,
                     W - w - (W - w) / 2, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  writeImage(out, result);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> a(argv + 1, argv + argc);
  try {
    if (a.empty() || a[0] == "-h" || a[0] == "--help") {
      std::cout << kUsage;
      return a.empty() ? 2 : 0;
    }
    const std::string& mode = a[0];
    if (mode == "info" && a.size() == 2) return info(a[1]);
    if (mode == "frames" && (a.size() == 4 || a.size() == 5))
      return frames(a[1], a[2], parsePositive("STEP", a[3]),
                    a.size() == 5 ? parsePositive("MAX", a[4]) : 1 << 30);
    if (mode == "clip" && a.size() == 4) return clip(a[1], a[2], parsePositive("N", a[3]));
    if (mode == "repeat" && a.size() == 4)
      return clip(a[1], a[2], 1 << 30, parsePositive("K", a[3]));
    if (mode == "letterbox" && a.size() == 5)
      return letterbox(a[1], a[2], parsePositive("W", a[3]), parsePositive("H", a[4]));
    throw UsageError("unknown mode or wrong number of arguments");
  } catch (const UsageError& e) {
    std::cerr << "aam25d-eval-video-tool: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "aam25d-eval-video-tool: " << e.what() << "\n";
    return 1;
  }
}
