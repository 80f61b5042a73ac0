#include "datasets/landmark_io.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <locale>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/text_case.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

std::string trim(const std::string& s) {
  const char* ws = " \t\r\n\f\v";
  size_t b = s.find_first_not_of(ws);
  if (b == std::string::npos) return "";
  size_t e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  std::string t;
  while (in >> t) out.push_back(t);
  return out;
}

std::string lineTag(int line_no) { return "line " + std::to_string(line_no) + ": "; }

// Whole file as lines; separate messages for the usual reasons a file cannot be read.
std::vector<std::string> readLines(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path, "file not found");
  if (fs::is_directory(path, ec)) throw Error(path, "is a folder, not a landmark file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open for reading (permissions?)");
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();  // files written on Windows
    lines.push_back(line);
  }
  if (in.bad()) throw Error(path, "read error");
  return lines;
}

// Locale-independent number parsing (from_chars), so "1,5" or "12abc" are rejected, not cut.
double parseNumber(const std::string& token, const std::string& path, int line_no) {
  const char* begin = token.data();
  const char* end = token.data() + token.size();
  if (begin != end && *begin == '+') ++begin;
  double value = 0;
  auto [ptr, err] = std::from_chars(begin, end, value);
  if (err != std::errc() || ptr != end || begin == end) {
    throw Error(path, lineTag(line_no) + "'" + token + "' is not a number");
  }
  if (!std::isfinite(value)) {
    throw Error(path, lineTag(line_no) + "'" + token + "' is not a finite number");
  }
  return value;
}

long parseInteger(const std::string& token, const std::string& path, int line_no,
                  const std::string& what) {
  const char* begin = token.data();
  const char* end = token.data() + token.size();
  if (begin != end && *begin == '+') ++begin;
  long value = 0;
  auto [ptr, err] = std::from_chars(begin, end, value);
  if (err != std::errc() || ptr != end || begin == end) {
    throw Error(path, lineTag(line_no) + what + " '" + token + "' is not an integer");
  }
  return value;
}

Landmarks2D finish(std::vector<Eigen::Vector2d> points, const std::string& path,
                   std::string scheme = "") {
  if (points.empty()) throw Error(path, "holds no points");
  Landmarks2D lm;
  lm.scheme = scheme.empty() ? schemeForCount(points.size()) : scheme;
  lm.points = std::move(points);
  lm.source = path;
  return lm;
}

// Size of an image, or empty when it cannot be read. Decodes the image: OpenCV 4.6 has no
// header-only query, and .asf files are read rarely enough for that to be fine.
cv::Size imageSize(const fs::path& image) {
  std::error_code ec;
  if (!fs::is_regular_file(image, ec)) return cv::Size();
  cv::Mat m = cv::imread(image.string(), cv::IMREAD_GRAYSCALE);
  return m.empty() ? cv::Size() : m.size();
}

const std::vector<std::string>& landmarkExtensions() {
  static const std::vector<std::string> exts = {".pts", ".json", ".dat", ".asf"};
  return exts;
}

void checkWritable(const std::string& path, const Landmarks2D& landmarks) {
  if (landmarks.points.empty()) throw Error(path, "no points to write");
  for (size_t i = 0; i < landmarks.points.size(); ++i) {
    if (!landmarks.points[i].allFinite()) {
      throw Error(path, "point " + std::to_string(i) + " is not finite; refusing to write it");
    }
  }
}

}  // namespace

Landmarks2D readPts(const std::string& path) {
  std::vector<std::string> lines = readLines(path);
  long n_points = -1;
  int n_points_line = 0;
  size_t i = 0;
  bool opened = false;
  for (; i < lines.size(); ++i) {
    const int line_no = static_cast<int>(i) + 1;
    std::string line = trim(lines[i]);
    if (line.empty()) continue;
    if (line == "{") {
      opened = true;
      ++i;
      break;
    }
    size_t colon = line.find(':');
    std::string key = colon == std::string::npos ? "" : trim(line.substr(0, colon));
    std::string value = colon == std::string::npos ? "" : trim(line.substr(colon + 1));
    if (key == "version") continue;  // iBUG files say 1; no other version is known
    if (key == "n_points") {
      n_points = parseInteger(value, path, line_no, "n_points");
      n_points_line = line_no;
      if (n_points < 0) throw Error(path, lineTag(line_no) + "negative n_points");
      continue;
    }
    throw Error(path, lineTag(line_no) + "unexpected '" + line +
                          "' in the header (expected "
                          "'version:', 'n_points:' or '{')");
  }
  if (!opened) throw Error(path, "no '{' opening the point list: not an iBUG .pts file");
  if (n_points < 0) throw Error(path, "no 'n_points:' line in the header");

  std::vector<Eigen::Vector2d> points;
  bool closed = false;
  for (; i < lines.size(); ++i) {
    const int line_no = static_cast<int>(i) + 1;
    std::vector<std::string> t = tokens(lines[i]);
    if (t.empty()) continue;
    if (closed) throw Error(path, lineTag(line_no) + "'" + trim(lines[i]) + "' after '}'");
    if (t.size() == 1 && t[0] == "}") {
      closed = true;
      continue;
    }
    if (t.size() != 2) {
      throw Error(path, lineTag(line_no) + "expected 'x y', got '" + trim(lines[i]) + "'");
    }
    // iBUG coordinates are 1-based; ours put (0,0) at the centre of the top-left pixel.
    points.emplace_back(parseNumber(t[0], path, line_no) - 1.0,
                        parseNumber(t[1], path, line_no) - 1.0);
  }
  if (!closed) throw Error(path, "missing '}' closing the point list (truncated file?)");
  if (static_cast<long>(points.size()) != n_points) {
    throw Error(path, "n_points: " + std::to_string(n_points) + " (line " +
                          std::to_string(n_points_line) + ") but " + std::to_string(points.size()) +
                          " points follow");
  }
  return finish(std::move(points), path);
}

Landmarks2D readDat(const std::string& path) {
  std::vector<std::string> lines = readLines(path);
  std::vector<Eigen::Vector2d> points;
  std::vector<int> index_line;  // line where each index was seen, to name duplicates
  for (size_t i = 0; i < lines.size(); ++i) {
    const int line_no = static_cast<int>(i) + 1;
    std::vector<std::string> t = tokens(lines[i]);
    if (t.empty()) continue;
    if (t.size() != 3) {
      throw Error(path, lineTag(line_no) + "expected 'index x y', got '" + trim(lines[i]) + "'");
    }
    long index = parseInteger(t[0], path, line_no, "index");
    if (index < 1) {
      throw Error(path, lineTag(line_no) + "index " + t[0] +
                            " is not positive (indices are "
                            "1-based)");
    }
    if (index <= static_cast<long>(points.size())) {
      throw Error(path, lineTag(line_no) + "duplicate index " + std::to_string(index) +
                            " (first on line " + std::to_string(index_line[index - 1]) + ")");
    }
    if (index != static_cast<long>(points.size()) + 1) {
      throw Error(path, lineTag(line_no) + "index " + std::to_string(index) + " where " +
                            std::to_string(points.size() + 1) +
                            " was expected (indices must run 1..N in order)");
    }
    points.emplace_back(parseNumber(t[1], path, line_no), parseNumber(t[2], path, line_no));
    index_line.push_back(line_no);
  }
  return finish(std::move(points), path);
}

Landmarks2D readAsf(const std::string& path, cv::Size image_size) {
  std::vector<std::string> lines = readLines(path);
  long count = -1;
  std::vector<Eigen::Vector2d> relative;
  std::string host_image;
  for (size_t i = 0; i < lines.size(); ++i) {
    const int line_no = static_cast<int>(i) + 1;
    std::string line = trim(lines[i]);
    if (line.empty() || line[0] == '#') continue;
    if (count < 0) {
      count = parseInteger(line, path, line_no, "point count");
      if (count < 0) throw Error(path, lineTag(line_no) + "negative point count");
      continue;
    }
    if (static_cast<long>(relative.size()) == count) {
      // The AAM-API writes the host image's file name after the points.
      if (host_image.empty()) {
        host_image = line;
        continue;
      }
      throw Error(path, lineTag(line_no) + "unexpected '" + line + "' after " +
                            std::to_string(count) + " points and the host image line");
    }
    std::vector<std::string> t = tokens(line);
    // <path#> <type> <x rel> <y rel> <point#> <from> <to>; some writers leave out point#.
    if (t.size() != 7 && t.size() != 6) {
      if (t.size() == 1 && count > static_cast<long>(relative.size())) {
        throw Error(path, lineTag(line_no) + "point count says " + std::to_string(count) +
                              " but only " + std::to_string(relative.size()) +
                              " point lines come before '" + line + "'");
      }
      throw Error(path,
                  lineTag(line_no) + "expected 'path type x y point from to', got '" + line + "'");
    }
    parseInteger(t[0], path, line_no, "path number");
    parseInteger(t[1], path, line_no, "point type");
    double x = parseNumber(t[2], path, line_no);
    double y = parseNumber(t[3], path, line_no);
    size_t next = 4;
    if (t.size() == 7) {
      long point_no = parseInteger(t[next++], path, line_no, "point number");
      if (point_no != static_cast<long>(relative.size())) {
        throw Error(path, lineTag(line_no) + "point number " + std::to_string(point_no) +
                              " where " + std::to_string(relative.size()) + " was expected");
      }
    }
    parseInteger(t[next], path, line_no, "'connects from'");
    parseInteger(t[next + 1], path, line_no, "'connects to'");
    // Pixel coordinates here mean the file is not an AAM-API one; say so rather than scale.
    if (x < -0.5 || x > 1.5 || y < -0.5 || y > 1.5) {
      throw Error(path, lineTag(line_no) + "coordinates (" + t[2] + ", " + t[3] +
                            ") are not relative to the image size (expected 0..1)");
    }
    relative.emplace_back(x, y);
  }
  if (count < 0) throw Error(path, "no point count line: not an .asf file");
  if (static_cast<long>(relative.size()) != count) {
    throw Error(path, "point count says " + std::to_string(count) + " but " +
                          std::to_string(relative.size()) + " points follow");
  }

  if (image_size.empty()) {
    fs::path dir = fs::path(path).parent_path();
    std::vector<fs::path> tried;
    if (!host_image.empty()) tried.push_back(dir / host_image);
    for (const char* ext : {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".ppm", ".pgm"}) {
      tried.push_back(fs::path(path).replace_extension(ext));
      tried.push_back(fs::path(path).replace_extension(upperCase(ext)));
    }
    for (const fs::path& p : tried) {
      image_size = imageSize(p);
      if (!image_size.empty()) break;
    }
    if (image_size.empty()) {
      throw Error(path,
                  "coordinates are relative to the image size, but no readable image was "
                  "found beside it (host image '" +
                      host_image +
                      "', or the same name with an "
                      "image extension); pass the image size");
    }
  }
  std::vector<Eigen::Vector2d> points;
  points.reserve(relative.size());
  for (const Eigen::Vector2d& r : relative) {
    points.emplace_back(r.x() * image_size.width, r.y() * image_size.height);
  }
  return finish(std::move(points), path);
}

Landmarks2D readLandmarksJson(const std::string& path) {
  std::vector<std::string> lines = readLines(path);  // the existence / access checks
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) throw Error(path, "expected a JSON object with \"points\"");
  if (!j.contains("points") || !j["points"].is_array()) {
    throw Error(path, "no \"points\" array");
  }
  std::string scheme;
  if (j.contains("scheme")) {
    if (!j["scheme"].is_string()) throw Error(path, "\"scheme\" is not a string");
    scheme = j["scheme"].get<std::string>();
  }
  std::vector<Eigen::Vector2d> points;
  const nlohmann::json& arr = j["points"];
  for (size_t i = 0; i < arr.size(); ++i) {
    const nlohmann::json& p = arr[i];
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
      throw Error(
          path, "points[" + std::to_string(i) + "] is not an [x, y] pair of numbers: " + p.dump());
    }
    Eigen::Vector2d v(p[0].get<double>(), p[1].get<double>());
    if (!v.allFinite()) throw Error(path, "points[" + std::to_string(i) + "] is not finite");
    points.push_back(v);
  }
  return finish(std::move(points), path, scheme);
}

Landmarks2D readLandmarks(const std::string& path, int expected_count) {
  const std::string ext = lowerCase(fs::path(path).extension().string());
  Landmarks2D lm;
  if (ext == ".pts") {
    lm = readPts(path);
  } else if (ext == ".dat") {
    lm = readDat(path);
  } else if (ext == ".asf") {
    lm = readAsf(path);
  } else if (ext == ".json") {
    lm = readLandmarksJson(path);
  } else {
    throw Error(
        path, "unknown landmark file extension '" + ext + "' (expected .pts, .asf, .dat or .json)");
  }
  if (expected_count >= 0 && lm.size() != static_cast<size_t>(expected_count)) {
    throw Error(path, "holds " + std::to_string(lm.size()) + " points, expected " +
                          std::to_string(expected_count));
  }
  return lm;
}

void writePts(const std::string& path, const Landmarks2D& landmarks) {
  checkWritable(path, landmarks);
  writeFileAtomically(path, [&](std::ostream& out) {
    out.imbue(std::locale::classic());
    out << std::setprecision(12);  // far below a pixel, without 17-digit noise
    out << "version: 1\nn_points: " << landmarks.size() << "\n{\n";
    for (const Eigen::Vector2d& p : landmarks.points) {
      out << p.x() + 1.0 << ' ' << p.y() + 1.0 << '\n';  // back to iBUG's 1-based pixels
    }
    out << "}\n";
  });
}

void writeLandmarksJson(const std::string& path, const Landmarks2D& landmarks) {
  checkWritable(path, landmarks);
  nlohmann::json j;
  j["scheme"] = landmarks.scheme.empty() ? schemeForCount(landmarks.size()) : landmarks.scheme;
  nlohmann::json points = nlohmann::json::array();
  for (const Eigen::Vector2d& p : landmarks.points) points.push_back({p.x(), p.y()});
  j["points"] = std::move(points);
  writeFileAtomically(path, [&](std::ostream& out) { out << j.dump() << '\n'; });
}

std::optional<std::string> findLandmarkFile(const std::string& image_path,
                                            const std::string& landmark_dir) {
  fs::path image(image_path);
  fs::path dir = landmark_dir.empty() ? image.parent_path() : fs::path(landmark_dir);
  const std::string stem = image.stem().string();
  for (const std::string& ext : landmarkExtensions()) {
    for (const std::string& e : {ext, upperCase(ext)}) {
      fs::path candidate = dir / (stem + e);
      std::error_code ec;
      if (fs::is_regular_file(candidate, ec)) return candidate.string();
    }
  }
  return std::nullopt;
}

std::optional<std::string> findLandmarkFile(const std::string& image_path) {
  return findLandmarkFile(image_path, "");
}

}  // namespace aam25d
