// The bad-input matrix of every command-line tool (issue 6): table-driven cases per tool. A case
// that must fail asserts a non-zero exit below 128, a message naming the file and the problem,
// and a scratch folder left exactly as it was (no partial output, no temporary file, no input
// modified: every file's bytes and mtime compared). A case that must work (spaces and non-ASCII
// names) asserts exit 0, the outputs there, no input modified and no temporary left.
//
// Cases not repeated here live beside the tools' own tests: build_bad_input_test.cpp (stereo
// frames that differ, a non-PNG .png, wrong landmark count and garbage .pts, calibration with
// missing keys or missing), inspect_tool_test.cpp (truncated, wrong magic, missing), fit_tool_test
// (missing/truncated/shape-only model, missing and non-image inputs, empty folder, no face,
// aspect ratio, missing landmark files, output folder under a file), calib and landmark tests.
#include <sys/stat.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "calib/calibration_io.h"
#include "common/crc32.h"
#include "common/error.h"
#include "common/model_file.h"
#include "common/record_file.h"
#include "datasets/landmark_io.h"
#include "gtest/gtest.h"
#include "small_model_fixture.h"
#include "test_data.h"
#include "two_camera_rig_fixture.h"

// The case tables list only the fields of Run a case needs.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

namespace aam25d {
namespace {

using test::fileBytes;
using test::shellQuoted;

namespace fs = std::filesystem;

void writeBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

// Re-seals the header CRC after an edit of the payload (docs/model-format.md: bytes 24-27).
void resealChecksum(std::vector<uint8_t>& bytes) {
  const uint32_t crc = crc32(bytes.data() + 32, bytes.size() - 32);
  std::memcpy(bytes.data() + 24, &crc, 4);
}

// Offset of the first dimension of record `name` (after name_len, name, dtype, ndim).
size_t recordDims(const std::vector<uint8_t>& bytes, const std::string& name) {
  std::string key = std::string(1, static_cast<char>(name.size())) + '\0' + name;
  auto it = std::search(bytes.begin(), bytes.end(), key.begin(), key.end());
  if (it == bytes.end()) throw Error("no record " + name);
  return (it - bytes.begin()) + key.size() + 2;
}

// A model whose `pdm.variances` (or `pdm2d.variances`) claims one more mode than `phi` has: its
// dims edited, the data given one more value so the record layout stays consistent, CRC resealed.
void makeSizesDisagree(const std::string& path, const std::string& record) {
  std::vector<uint8_t> b = fileBytes(path);
  const size_t dims = recordDims(b, record);
  uint64_t n = 0;
  std::memcpy(&n, b.data() + dims, 8);
  const uint64_t n1 = n + 1;
  std::memcpy(b.data() + dims, &n1, 8);
  const double one = 1.0;
  const auto* p = reinterpret_cast<const uint8_t*>(&one);
  b.insert(b.begin() + dims + 8 + 8 * n, p, p + 8);
  const uint64_t payload = b.size() - 32;
  std::memcpy(b.data() + 16, &payload, 8);
  resealChecksum(b);
  writeBytes(path, b);
}

// Rewrites the meta record's feature type (the checksum recomputed): what a newer minor version
// with a feature type this one does not know would write.
void setFeatureType(const std::string& path, const std::string& name) {
  RecordFile file = decodeRecordFile(fileBytes(path), path, kModelMagic);
  Record& meta = file.records.at("meta");
  std::string text(meta.bytes.begin(), meta.bytes.end());
  const std::string grey = "\"features\":\"grey\"";
  text.replace(text.find(grey), grey.size(), "\"features\":\"" + name + "\"");
  meta.bytes.assign(text.begin(), text.end());
  meta.dims = {meta.bytes.size()};
  file.minor = 9;
  writeBytes(path, encodeRecordFile(file));
}

void setVersion(const std::string& path, uint16_t major, uint16_t minor) {
  std::vector<uint8_t> b = fileBytes(path);
  std::memcpy(b.data() + 8, &major, 2);
  std::memcpy(b.data() + 10, &minor, 2);
  writeBytes(path, b);
}

// Everything under a folder: regular files by size, mtime and bytes; folders by name.
struct Entry {
  bool dir = false;
  fs::file_time_type mtime;
  std::vector<uint8_t> bytes;
  bool operator==(const Entry& o) const {
    return dir == o.dir && (dir || (mtime == o.mtime && bytes == o.bytes));
  }
};
std::map<std::string, Entry> snapshot(const std::string& root) {
  std::map<std::string, Entry> out;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    Entry e;
    e.dir = it->is_directory();
    if (!e.dir) {
      e.mtime = fs::last_write_time(it->path());
      e.bytes = fileBytes(it->path().string());
    }
    out[it->path().string()] = std::move(e);
  }
  return out;
}

// What one case runs and expects.
struct Run {
  std::string args;                  // after the tool's path (already quoted)
  std::string names;                 // a file the message must name (failures)
  std::vector<std::string> says;     // substrings of the message
  std::vector<std::string> creates;  // outputs of a case that must work (paths or folders)
  long ulimit_kb = -1;               // `ulimit -f` (1024-byte blocks) for a disk-full write
  bool unreadable_input = false;     // relies on chmod 000: skipped as root
};
using Setup = std::function<Run(const std::string& dir)>;
struct Case {
  std::string name;
  Setup setup;
};
std::ostream& operator<<(std::ostream& o, const Case& c) { return o << c.name; }
std::string caseName(const ::testing::TestParamInfo<Case>& info) { return info.param.name; }

void runCase(const std::string& tool, const Case& c) {
  const std::string dir = test::makeScratchDir("matrix");
  const Run r = c.setup(dir);
  if (r.unreadable_input && ::geteuid() == 0) {
    fs::remove_all(dir);
    GTEST_SKIP() << "running as root: chmod 000 does not stop reading";
  }
  const auto before = snapshot(dir);
  std::string cmd = shellQuoted(test::toolPath(tool)) + " " + r.args;
  if (r.ulimit_kb >= 0) {
    // Inside the bash -c '...' wrapper the (quote-free) paths are double-quoted instead.
    for (char& ch : cmd)
      if (ch == '\'') ch = '"';
    cmd = "bash -c 'ulimit -f " + std::to_string(r.ulimit_kb) + "; exec " + cmd + "'";
  }
  std::string out;
  const int rc = test::runCommand(cmd + " </dev/null", &out);
  const auto after = snapshot(dir);
  std::string last = out.substr(0, out.find_last_not_of("\n") + 1);  // the error line
  last = last.substr(last.find_last_of('\n') + 1);
  if (r.creates.empty()) {
    EXPECT_GT(rc, 0) << out;
    EXPECT_LT(rc, 128) << out;
    EXPECT_NE(out.find(r.names), std::string::npos) << "expected '" << r.names << "' in:\n" << out;
    for (const std::string& s : r.says)
      EXPECT_NE(out.find(s), std::string::npos) << "expected '" << s << "' in:\n" << out;
    // Nothing new is left behind, not even an empty output folder (aam25d-fit creates -o
    // before it fits and removes it again when the run fails before writing into it).
    for (const auto& [path, e] : after)
      EXPECT_TRUE(before.count(path)) << "left behind: " << path << "\n" << out;
    for (const auto& [path, e] : before) {
      auto it = after.find(path);
      EXPECT_TRUE(it != after.end() && it->second == e) << "modified or removed: " << path;
    }
    std::printf("[%s] exit %d: %s\n", c.name.c_str(), rc, last.c_str());
  } else {
    EXPECT_EQ(rc, 0) << out;
    EXPECT_NE(out.find(r.names), std::string::npos) << "expected '" << r.names << "' in:\n" << out;
    for (const std::string& s : r.says)
      EXPECT_NE(out.find(s), std::string::npos) << "expected '" << s << "' in:\n" << out;
    for (const std::string& p : r.creates) EXPECT_TRUE(fs::exists(p)) << p << "\n" << out;
    for (const auto& [path, e] : before) {
      auto it = after.find(path);
      EXPECT_TRUE(it != after.end() && it->second == e) << "input modified: " << path;
    }
    for (const auto& [path, e] : after) {
      if (before.count(path)) continue;
      bool expected = false;
      for (const std::string& p : r.creates)
        expected = expected || path == p || path.rfind(p + "/", 0) == 0;
      EXPECT_TRUE(expected) << "unexpected output: " << path;
      EXPECT_EQ(fs::path(path).filename().string().find(".tmp"), std::string::npos) << path;
    }
    std::printf("[%s] exit %d (works)\n", c.name.c_str(), rc);
  }
  // chmod 000 leftovers must not stop the clean-up.
  for (auto& p : fs::recursive_directory_iterator(dir))
    fs::permissions(p.path(), fs::perms::owner_all, fs::perm_options::add);
  fs::remove_all(dir);
}

bool haveImm() { return fs::is_directory(test::sharedData("imm")); }
bool haveChessboard() { return fs::is_directory(test::sharedData("stereo-chessboard")); }

// IMM images 01-1m, 01-2m, 02-1m, 02-2m (with their .dat) copied into `dir` as `prefix`N.jpg.
void copyImm(const std::string& dir, int count = 4, const std::string& prefix = "") {
  fs::create_directories(dir);
  const char* stems[] = {"01-1m", "01-2m", "02-1m", "02-2m", "03-1m", "03-2m"};
  for (int i = 0; i < count; ++i) {
    const std::string to = dir + "/" + (prefix.empty() ? stems[i] : prefix + std::to_string(i + 1));
    fs::copy_file(test::sharedData(std::string("imm/") + stems[i] + ".jpg"), to + ".jpg");
    fs::copy_file(test::sharedData(std::string("imm/") + stems[i] + ".dat"), to + ".dat");
  }
}

// A valid 2D AAM of four IMM images, built once per tool binary and kept beside the build
// (the tool writes atomically, so tests building it at the same time do not clash).
std::string valid2dModel() {
  const std::string dir = std::string(AAM25D_BUILD_DIR) + "/test-fixtures/bad-input-matrix";
  const std::string model = dir + "/imm4-2d.aam25d";
  std::error_code ec;
  if (fs::exists(model) &&
      fs::last_write_time(model) > fs::last_write_time(test::toolPath("aam25d-build"), ec))
    return model;
  const std::string images = test::makeScratchDir("matrix-model");
  copyImm(images);
  fs::create_directories(dir);
  std::string out;
  if (test::runCommand(shellQuoted(test::toolPath("aam25d-build")) + " --2d " +
                           shellQuoted(images) + " -o " + shellQuoted(model),
                       &out) != 0)
    throw Error("building the matrix's 2D model failed:\n" + out);
  fs::remove_all(images);
  return model;
}

// A small 3D shape model (three points), as inspect_tool_test.cpp.

// ------------------------------------------------------------------------------------------
// aam25d-calib: the OpenCV stereo sample, 5 pairs, no joint refinement (about a second).

void copyChessboard(const std::string& dir, const std::string& side, int from = 1, int to = 5) {
  fs::create_directories(dir);
  for (int i = from; i <= to; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%s%02d.jpg", side.c_str(), i);
    fs::copy_file(test::sharedData(std::string("stereo-chessboard/") + name), dir + "/" + name);
  }
}

std::string calibArgs(const std::string& left, const std::string& right, const std::string& out) {
  return "--left " + shellQuoted(left) + " --right " + shellQuoted(right) + " --no-refine -o " +
         shellQuoted(out);
}

std::vector<Case> calibCases() {
  auto both = [](const std::string& d) {
    copyChessboard(d + "/left", "left");
    copyChessboard(d + "/right", "right");
  };
  return {
      {"MissingFolder",
       [](const std::string& d) {
         copyChessboard(d + "/right", "right");
         return Run{calibArgs(d + "/nothere", d + "/right", d + "/rig.yml"),
                    d + "/nothere",
                    {"not found"}};
       }},
      {"EmptyFolders",
       [](const std::string& d) {
         fs::create_directories(d + "/left");
         fs::create_directories(d + "/right");
         return Run{
             calibArgs(d + "/left", d + "/right", d + "/rig.yml"), d + "/left", {"no images"}};
       }},
      {"FolderGivenAsAFile",
       [both](const std::string& d) {
         both(d);
         writeText(d + "/notes.txt", "x");
         return Run{calibArgs(d + "/notes.txt", d + "/right", d + "/rig.yml"),
                    d + "/notes.txt",
                    {"not an image folder"}};
       }},
      // One unreadable frame is skipped and named in the report (calibrateRig's policy); the
      // rest calibrates.
      {"OneNonImageFileIsSkippedByName",
       [both](const std::string& d) {
         both(d);
         writeText(d + "/left/left03.jpg", "not a jpeg");
         return Run{calibArgs(d + "/left", d + "/right", d + "/rig.yml"),
                    "left03.jpg",
                    {"cannot read image"},
                    {d + "/rig.yml"}};
       }},
      {"OnlyNonImageFiles",
       [](const std::string& d) {
         copyChessboard(d + "/right", "right", 1, 3);
         fs::create_directories(d + "/left");
         for (int i = 1; i <= 3; ++i)
           writeText(d + "/left/left0" + std::to_string(i) + ".jpg", "x");
         return Run{
             calibArgs(d + "/left", d + "/right", d + "/rig.yml"), "left01.jpg", {"could be read"}};
       }},
      {"FolderWhereAnImageIsExpected",
       [both](const std::string& d) {
         both(d);
         fs::remove(d + "/left/left03.jpg");
         fs::create_directories(d + "/left/left03.jpg");
         return Run{
             calibArgs(d + "/left", d + "/right", d + "/rig.yml"), "right03.jpg", {"frame number"}};
       }},
      {"OneUnreadableImageIsSkippedByName",  // as a non-image file
       [both](const std::string& d) {
         both(d);
         fs::permissions(d + "/left/left02.jpg", fs::perms::none);
         return Run{calibArgs(d + "/left", d + "/right", d + "/rig.yml"),
                    "left02.jpg",
                    {"cannot read image"},
                    {d + "/rig.yml"},
                    -1,
                    true};
       }},
      {"NoCommonFrames",
       [](const std::string& d) {
         copyChessboard(d + "/left", "left", 1, 4);
         copyChessboard(d + "/right", "right", 6, 9);
         return Run{calibArgs(d + "/left", d + "/right", d + "/rig.yml"),
                    "left01.jpg",
                    {"right06.jpg", "frame number"}};
       }},
      {"OutputUnderARegularFile",
       [both](const std::string& d) {
         both(d);
         writeText(d + "/file", "x");
         return Run{calibArgs(d + "/left", d + "/right", d + "/file/rig.yml"),
                    d + "/file/rig.yml",
                    {"output folder"}};
       }},
      {"OutputIsAFolder",
       [both](const std::string& d) {
         both(d);
         fs::create_directories(d + "/rig.yml");
         return Run{calibArgs(d + "/left", d + "/right", d + "/rig.yml"),
                    d + "/rig.yml",
                    {"Is a directory"}};
       }},
      {"DiskFull",
       [both](const std::string& d) {
         both(d);
         return Run{calibArgs(d + "/left", d + "/right", d + "/rig.yml"),
                    d + "/rig.yml",
                    {"write failed"},
                    {},
                    0};
       }},
      {"SpacesAndNonAsciiNamesWork",
       [](const std::string& d) {
         copyChessboard(d + "/linke Kamera é", "left");
         copyChessboard(d + "/правая camera", "right");
         const std::string out = d + "/résultat 1.yml";
         return Run{calibArgs(d + "/linke Kamera é", d + "/правая camera", out), "", {}, {out}};
       }},
  };
}

class CalibMatrix : public ::testing::TestWithParam<Case> {};
TEST_P(CalibMatrix, Case) {
  if (!haveChessboard()) GTEST_SKIP() << "no shared data";
  runCase("aam25d-calib", GetParam());
}
INSTANTIATE_TEST_SUITE_P(BadInput, CalibMatrix, ::testing::ValuesIn(calibCases()), caseName);

// ------------------------------------------------------------------------------------------
// aam25d-build --stereo: the synthetic two-camera rig test::twoCameraRig() (three frames
// of a five-point face), and --2d on four IMM images.

// Writes rig.yml and DIR/<left,right>/img_N.{png,pts}; returns the build arguments before -o.
std::string stereoCapture(const std::string& d, const std::string& left = "left",
                          const std::string& right = "right") {
  const Rig rig = test::twoCameraRig();
  writeRig(d + "/rig.yml", rig);
  const std::string cams[2] = {left, right};
  for (int c = 0; c < 2; ++c) {
    fs::create_directories(d + "/" + cams[c]);
    for (int f = 1; f <= 3; ++f) {
      const std::string stem = d + "/" + cams[c] + "/img_" + std::to_string(f);
      cv::Mat image(240, 320, CV_8UC1);
      cv::randu(image, cv::Scalar(0), cv::Scalar(255));
      cv::imwrite(stem + ".png", image);
      Landmarks2D lm;
      for (int i = 0; i < 5; ++i) {
        const Eigen::Vector3d X(60 + 12 * i, -20 + 25 * (i % 2) + f, 600 + 15 * (i % 3));
        lm.points.push_back(projectPoint(rig.cameras[c], rig.poses[c].apply(X)));
      }
      writePts(stem + ".pts", lm);
    }
  }
  return "--stereo " + shellQuoted(d + "/" + left) + " " + shellQuoted(d + "/" + right) +
         " --calib " + shellQuoted(d + "/rig.yml");
}

// Replaces the second point of a .pts file by `value` (e.g. "nan 12", "inf 3").
void poisonPts(const std::string& path, const std::string& value) {
  std::ifstream in(path);
  std::string text, line;
  int row = 0;
  while (std::getline(in, line)) {
    const bool point = !line.empty() && (std::isdigit(line[0]) || line[0] == '-');
    text += (point && row++ == 1 ? value : line) + "\n";
  }
  writeText(path, text);
}

std::vector<Case> buildCases() {
  auto o = [](const std::string& d) { return " -o " + shellQuoted(d + "/out.aam25d"); };
  return {
      {"StereoMissingFolder",
       [o](const std::string& d) {
         stereoCapture(d);
         return Run{"--stereo " + shellQuoted(d + "/left") + " " + shellQuoted(d + "/gone") +
                        " --calib " + shellQuoted(d + "/rig.yml") + o(d),
                    d + "/gone",
                    {"not found"}};
       }},
      {"StereoEmptyFolders",
       [o](const std::string& d) {
         writeRig(d + "/rig.yml", test::twoCameraRig());
         fs::create_directories(d + "/left");
         fs::create_directories(d + "/right");
         return Run{"--stereo " + shellQuoted(d + "/left") + " " + shellQuoted(d + "/right") +
                        " --calib " + shellQuoted(d + "/rig.yml") + o(d),
                    d + "/left",
                    {"no images"}};
       }},
      {"StereoNaNLandmark",
       [o](const std::string& d) {
         const std::string a = stereoCapture(d);
         poisonPts(d + "/left/img_2.pts", "nan 17");
         return Run{a + o(d), "img_2.pts", {"'nan' is not a finite number"}};
       }},
      {"StereoInfLandmark",
       [o](const std::string& d) {
         const std::string a = stereoCapture(d);
         poisonPts(d + "/right/img_3.pts", "12 inf");
         return Run{a + o(d), "img_3.pts", {"'inf' is not a finite number"}};
       }},
      {"StereoFolderWhereAnImageIsExpected",
       [o](const std::string& d) {
         const std::string a = stereoCapture(d);
         fs::remove(d + "/left/img_1.png");
         fs::create_directories(d + "/left/img_1.png");
         return Run{a + o(d), "img_1.png", {}};
       }},
      {"StereoUnreadableImage",
       [o](const std::string& d) {
         const std::string a = stereoCapture(d);
         fs::permissions(d + "/right/img_1.png", fs::perms::none);
         return Run{a + o(d), "img_1.png", {}, {}, -1, true};
       }},
      {"StereoThreeFoldersForATwoCameraRig",
       [o](const std::string& d) {
         stereoCapture(d);
         fs::copy(d + "/right", d + "/third");
         return Run{"--stereo " + shellQuoted(d + "/left") + " " + shellQuoted(d + "/right") + " " +
                        shellQuoted(d + "/third") + " --calib " + shellQuoted(d + "/rig.yml") +
                        o(d),
                    d + "/left",
                    {"3 folders but the calibration has 2 cameras"}};
       }},
      {"SingularK",
       [o](const std::string& d) {
         const std::string a = stereoCapture(d);
         // K2 with fy = 0 (singular), edited into the YAML of the valid rig.
         std::ifstream in(d + "/rig.yml");
         std::string text((std::istreambuf_iterator<char>(in)), {});
         const size_t data = text.find("data:", text.find("K2:"));
         const size_t end = text.find("]", data);
         text = text.substr(0, data) + "data: [ 800., 0., 160., 0., 0., 120., 0., 0., 1. " +
                text.substr(end);
         writeText(d + "/rig.yml", text);
         return Run{a + o(d), "rig.yml", {"K2"}};
       }},
      {"StereoOutputUnderARegularFile",
       [](const std::string& d) {
         const std::string a = stereoCapture(d);
         writeText(d + "/file", "x");
         return Run{a + " -o " + shellQuoted(d + "/file/out.aam25d"),
                    d + "/file/out.aam25d",
                    {"output folder"}};
       }},
      {"StereoSpacesAndNonAsciiNamesWork",
       [](const std::string& d) {
         const std::string a = stereoCapture(d, "caméra gauche", "右 camera");
         const std::string out = d + "/modèle 1.aam25d";
         return Run{a + " -o " + shellQuoted(out), "", {}, {out}};
       }},
      {"PhotosWithNoAnnotatedImage",
       [o](const std::string& d) {
         const std::string a = stereoCapture(d);
         fs::create_directories(d + "/photos");
         cv::imwrite(d + "/photos/unannotated.jpg", cv::Mat(200, 300, CV_8UC1, cv::Scalar(9)));
         return Run{a + " --photos " + shellQuoted(d + "/photos") + o(d),
                    d + "/photos",
                    {"none of the 1 photographs could be used", "unannotated.jpg"}};
       }},
      {"PhotosEmptyFolder",
       [o](const std::string& d) {
         const std::string a = stereoCapture(d);
         fs::create_directories(d + "/photos");
         return Run{a + " --photos " + shellQuoted(d + "/photos") + o(d), d + "/photos", {}};
       }},
      {"TwoDMissingFolder",
       [o](const std::string& d) {
         return Run{"--2d " + shellQuoted(d + "/nothere") + o(d), d + "/nothere", {"not found"}};
       }},
      {"TwoDEmptyFolder",
       [o](const std::string& d) {
         fs::create_directories(d + "/imm");
         return Run{"--2d " + shellQuoted(d + "/imm") + o(d), d + "/imm", {"no images"}};
       }},
      {"UnknownFeatureType",
       [o](const std::string& d) {
         copyImm(d + "/imm");
         return Run{"--2d " + shellQuoted(d + "/imm") + " --features hog" + o(d),
                    "--features",
                    {"grey, igo, dsift", "'hog'"}};
       }},
      {"NegativeBand",
       [o](const std::string& d) {
         copyImm(d + "/imm");
         return Run{
             "--2d " + shellQuoted(d + "/imm") + " --band -0.1" + o(d), "--band", {"[0, 0.5]"}};
       }},
      {"TwoDWrongLandmarkCount",
       [o](const std::string& d) {
         copyImm(d + "/imm");
         fs::remove(d + "/imm/02-1m.dat");
         Landmarks2D lm;
         for (int i = 0; i < 5; ++i) lm.points.emplace_back(100 + 10 * i, 200);
         writePts(d + "/imm/02-1m.pts", lm);
         return Run{"--2d " + shellQuoted(d + "/imm") + o(d),
                    "02-1m.pts",
                    {"holds 5 points, expected 58"}};
       }},
      {"TwoDNaNLandmark",
       [o](const std::string& d) {
         copyImm(d + "/imm");
         fs::remove(d + "/imm/01-2m.dat");
         Landmarks2D lm = readLandmarks(test::sharedData("imm/01-2m.dat"));
         writePts(d + "/imm/01-2m.pts", lm);
         poisonPts(d + "/imm/01-2m.pts", "nan 250");
         return Run{"--2d " + shellQuoted(d + "/imm") + o(d),
                    "01-2m.pts",
                    {"'nan' is not a finite number"}};
       }},
      {"TwoDNonImageFile",
       [o](const std::string& d) {
         copyImm(d + "/imm");
         writeText(d + "/imm/02-2m.jpg", "no jpeg here");
         return Run{
             "--2d " + shellQuoted(d + "/imm") + o(d), "02-2m.jpg", {"cannot read the image"}};
       }},
      {"TwoDFailureKeepsThePreviousModel",
       [](const std::string& d) {
         copyImm(d + "/imm");
         fs::copy_file(valid2dModel(), d + "/out.aam25d");
         writeText(d + "/imm/02-2m.jpg", "no jpeg here");
         return Run{"--2d " + shellQuoted(d + "/imm") + " -o " + shellQuoted(d + "/out.aam25d"),
                    "02-2m.jpg",
                    {}};
       }},
      {"TwoDOutputIsAFolder",
       [](const std::string& d) {
         copyImm(d + "/imm");
         fs::create_directories(d + "/out.aam25d");
         return Run{"--2d " + shellQuoted(d + "/imm") + " -o " + shellQuoted(d + "/out.aam25d"),
                    d + "/out.aam25d",
                    {"Is a directory"}};
       }},
      {"TwoDDiskFullInTheTextureCache",
       [o](const std::string& d) {
         copyImm(d + "/imm");
         return Run{
             "--2d " + shellQuoted(d + "/imm") + o(d), "temporary file", {"disk full"}, {}, 50};
       }},
      {"TwoDDiskFullWritingTheModel",
       [o](const std::string& d) {
         copyImm(d + "/imm");
         // Above the texture cache (4 textures of ~25,000 floats), below the model's size.
         const long kb = static_cast<long>(fs::file_size(valid2dModel()) / 1024 / 2);
         return Run{
             "--2d " + shellQuoted(d + "/imm") + o(d), d + "/out.aam25d", {"write failed"}, {}, kb};
       }},
      {"TwoDSpacesAndNonAsciiNamesWork",
       [](const std::string& d) {
         copyImm(d + "/visages été", 4, "Gesicht Nr ");
         const std::string out = d + "/modèle 2d.aam25d";
         return Run{
             "--2d " + shellQuoted(d + "/visages été") + " -o " + shellQuoted(out), "", {}, {out}};
       }},
  };
}

class BuildMatrix : public ::testing::TestWithParam<Case> {};
TEST_P(BuildMatrix, Case) {
  if (GetParam().name.rfind("TwoD", 0) == 0 && !haveImm()) GTEST_SKIP() << "no shared data";
  runCase("aam25d-build", GetParam());
}
INSTANTIATE_TEST_SUITE_P(BadInput, BuildMatrix, ::testing::ValuesIn(buildCases()), caseName);

// ------------------------------------------------------------------------------------------
// aam25d-inspect: a small shape model (saveModel) edited byte by byte.

std::vector<Case> inspectCases() {
  auto model = [](const std::string& d) {
    saveModel(test::smallShapeModel(), d + "/m.aam25d");
    return d + "/m.aam25d";
  };
  return {
      {"OtherMajorVersion",
       [model](const std::string& d) {
         const std::string m = model(d);
         setVersion(m, 2, 0);
         return Run{shellQuoted(m), m, {"version 2.0 is not supported"}};
       }},
      {"NewerMinorVersionWorks",
       [model](const std::string& d) {
         const std::string m = model(d);
         setVersion(m, 1, 9);
         return Run{shellQuoted(m) + " --json", "", {}, {m}};
       }},
      {"SizesDisagree",
       [model](const std::string& d) {
         const std::string m = model(d);
         makeSizesDisagree(m, "pdm.variances");
         return Run{shellQuoted(m), m, {"pdm.variances"}};
       }},
      {"ChecksumMismatch",
       [model](const std::string& d) {
         const std::string m = model(d);
         std::vector<uint8_t> b = fileBytes(m);
         b[b.size() - 5] ^= 0x10;
         writeBytes(m, b);
         return Run{shellQuoted(m), m, {"checksum"}};
       }},
      {"EmptyFile",
       [](const std::string& d) {
         writeText(d + "/m.aam25d", "");
         return Run{shellQuoted(d + "/m.aam25d"), d + "/m.aam25d", {"truncated"}};
       }},
      {"FolderGivenAsModel",
       [](const std::string& d) {
         fs::create_directories(d + "/m.aam25d");
         return Run{shellQuoted(d + "/m.aam25d"), d + "/m.aam25d", {"is a folder"}};
       }},
      {"UnreadableModel",
       [model](const std::string& d) {
         const std::string m = model(d);
         fs::permissions(m, fs::perms::none);
         return Run{shellQuoted(m), m, {}, {}, -1, true};
       }},
      {"PicturesUnderARegularFile",
       [model](const std::string& d) {
         const std::string m = model(d);
         writeText(d + "/file", "x");
         return Run{
             shellQuoted(m) + " --pictures " + shellQuoted(d + "/file/pics"), d + "/file/pics", {}};
       }},
      {"PicturesDiskFull",
       [model](const std::string& d) {
         const std::string m = model(d);
         return Run{
             shellQuoted(m) + " --pictures " + shellQuoted(d + "/pics"), d + "/pics", {}, {}, 0};
       }},
      {"SpacesAndNonAsciiNamesWork",
       [](const std::string& d) {
         const std::string m = d + "/mödel ñ 1.aam25d";
         saveModel(test::smallShapeModel(), m);
         return Run{shellQuoted(m) + " --pictures " + shellQuoted(d + "/bilder ü"),
                    "",
                    {},
                    {m, d + "/bilder ü"}};
       }},
  };
}

class InspectMatrix : public ::testing::TestWithParam<Case> {};
TEST_P(InspectMatrix, Case) { runCase("aam25d-inspect", GetParam()); }
INSTANTIATE_TEST_SUITE_P(BadInput, InspectMatrix, ::testing::ValuesIn(inspectCases()), caseName);

// ------------------------------------------------------------------------------------------
// aam25d-fit and aam25d-landmark --model: the 2D AAM of four IMM images, fitted (SIC) to IMM
// image 03-1m, from its landmarks (fit) or Viola-Jones (landmark).

std::string copyModel(const std::string& d, const std::string& name = "m.aam25d") {
  fs::copy_file(valid2dModel(), d + "/" + name);
  return d + "/" + name;
}

std::string fitImage(const std::string& d, const std::string& stem = "face") {
  fs::create_directories(fs::path(d + "/" + stem).parent_path());
  fs::copy_file(test::sharedData("imm/03-1m.jpg"), d + "/" + stem + ".jpg");
  fs::copy_file(test::sharedData("imm/03-1m.dat"), d + "/" + stem + ".dat");
  return d + "/" + stem + ".jpg";
}

std::string fitArgs(const std::string& model, const std::string& input, const std::string& out) {
  return "--model " + shellQuoted(model) +
         " --algorithm sic2d --max-iterations 10 --init landmarks " + shellQuoted(input) + " -o " +
         shellQuoted(out);
}

std::vector<Case> fitCases() {
  return {
      {"OtherMajorVersion",
       [](const std::string& d) {
         const std::string m = copyModel(d);
         setVersion(m, 3, 1);
         return Run{fitArgs(m, fitImage(d), d + "/out"), m, {"not supported"}};
       }},
      {"ModelOfAnUnknownFeatureType",
       [](const std::string& d) {
         const std::string m = copyModel(d);
         setFeatureType(m, "lbp16");
         return Run{fitArgs(m, fitImage(d), d + "/out"), m, {"'lbp16'", "does not know"}};
       }},
      {"SizesDisagree",
       [](const std::string& d) {
         const std::string m = copyModel(d);
         makeSizesDisagree(m, "pdm2d.variances");
         return Run{fitArgs(m, fitImage(d), d + "/out"), m, {"pdm2d.variances"}};
       }},
      {"NaNInTheLandmarkFile",
       [](const std::string& d) {
         const std::string image = fitImage(d);
         fs::remove(d + "/face.dat");
         writePts(d + "/face.pts", readLandmarks(test::sharedData("imm/03-1m.dat")));
         poisonPts(d + "/face.pts", "nan 200");
         return Run{fitArgs(copyModel(d), image, d + "/out"),
                    d + "/face.pts",
                    {"'nan' is not a finite number"}};
       }},
      {"InfInTheLandmarkFile",
       [](const std::string& d) {
         const std::string image = fitImage(d);
         fs::remove(d + "/face.dat");
         writePts(d + "/face.pts", readLandmarks(test::sharedData("imm/03-1m.dat")));
         poisonPts(d + "/face.pts", "300 -inf");
         return Run{fitArgs(copyModel(d), image, d + "/out"),
                    d + "/face.pts",
                    {"'-inf' is not a finite number"}};
       }},
      {"UnreadableImage",
       [](const std::string& d) {
         const std::string image = fitImage(d);
         fs::permissions(image, fs::perms::none);
         return Run{fitArgs(copyModel(d), image, d + "/out"), image, {}, {}, -1, true};
       }},
      {"FolderWhereTheModelIsExpected",
       [](const std::string& d) {
         fs::create_directories(d + "/m.aam25d");
         return Run{
             fitArgs(d + "/m.aam25d", fitImage(d), d + "/out"), d + "/m.aam25d", {"is a folder"}};
       }},
      {"DiskFull",
       [](const std::string& d) {
         return Run{fitArgs(copyModel(d), fitImage(d), d + "/out"), d + "/out", {}, {}, 0};
       }},
      {"SpacesAndNonAsciiNamesWork",
       [](const std::string& d) {
         const std::string m = copyModel(d, "modèle 2d.aam25d");
         const std::string image = fitImage(d, "Bilder ä/Gesicht ñ 1");
         const std::string out = d + "/résultats fit";
         return Run{fitArgs(m, image, out), "", {}, {out}};
       }},
  };
}

class FitMatrix : public ::testing::TestWithParam<Case> {};
TEST_P(FitMatrix, Case) {
  if (!haveImm()) GTEST_SKIP() << "no shared data";
  runCase("aam25d-fit", GetParam());
}
INSTANTIATE_TEST_SUITE_P(BadInput, FitMatrix, ::testing::ValuesIn(fitCases()), caseName);

std::string landmarkArgs(const std::string& dir, const std::string& model,
                         const std::string& out = "") {
  return shellQuoted(dir) + " --model " + shellQuoted(model) +
         " --algorithm sic2d --max-iterations 10" + (out.empty() ? "" : " -o " + shellQuoted(out));
}

std::vector<Case> landmarkCases() {
  // An image folder without landmark files (the tool writes them).
  auto images = [](const std::string& d, const std::string& sub = "imgs") {
    fs::create_directories(d + "/" + sub);
    fs::copy_file(test::sharedData("imm/03-1m.jpg"), d + "/" + sub + "/03-1m.jpg");
    return d + "/" + sub;
  };
  return {
      {"MissingFolder",
       [](const std::string& d) {
         return Run{landmarkArgs(d + "/nothere", copyModel(d)), d + "/nothere", {"not found"}};
       }},
      {"EmptyFolder",
       [](const std::string& d) {
         fs::create_directories(d + "/imgs");
         return Run{landmarkArgs(d + "/imgs", copyModel(d)), d + "/imgs", {"no images"}};
       }},
      {"OnlyNonImageFiles",
       [](const std::string& d) {
         fs::create_directories(d + "/imgs");
         writeText(d + "/imgs/a.jpg", "text");
         return Run{landmarkArgs(d + "/imgs", copyModel(d)), "a.jpg", {"unreadable"}};
       }},
      {"MissingModel",
       [images](const std::string& d) {
         return Run{landmarkArgs(images(d), d + "/none.aam25d"), d + "/none.aam25d", {}};
       }},
      {"TruncatedModel",
       [images](const std::string& d) {
         const std::string m = copyModel(d);
         fs::resize_file(m, fs::file_size(m) / 2);
         return Run{landmarkArgs(images(d), m), m, {"truncated"}};
       }},
      {"OtherMajorVersion",
       [images](const std::string& d) {
         const std::string m = copyModel(d);
         setVersion(m, 2, 0);
         return Run{landmarkArgs(images(d), m), m, {"not supported"}};
       }},
      {"SizesDisagree",
       [images](const std::string& d) {
         const std::string m = copyModel(d);
         makeSizesDisagree(m, "pdm2d.variances");
         return Run{landmarkArgs(images(d), m), m, {"pdm2d.variances"}};
       }},
      {"OutputUnderARegularFile",
       [images](const std::string& d) {
         const std::string dir = images(d);
         writeText(d + "/file", "x");
         return Run{landmarkArgs(dir, copyModel(d), d + "/file/out"), d + "/file/out", {}};
       }},
      {"DiskFull",
       [images](const std::string& d) {
         return Run{landmarkArgs(images(d), copyModel(d)), "03-1m.pts", {}, {}, 0};
       }},
      {"SpacesAndNonAsciiNamesWork",
       [](const std::string& d) {
         const std::string dir = d + "/Gesichter é";
         fs::create_directories(dir);
         fs::copy_file(test::sharedData("imm/03-1m.jpg"), dir + "/лицо 1.jpg");
         return Run{landmarkArgs(dir, copyModel(d, "mödel.aam25d")), "", {}, {dir + "/лицо 1.pts"}};
       }},
  };
}

class LandmarkMatrix : public ::testing::TestWithParam<Case> {};
TEST_P(LandmarkMatrix, Case) {
  if (!haveImm()) GTEST_SKIP() << "no shared data";
  runCase("aam25d-landmark", GetParam());
}
INSTANTIATE_TEST_SUITE_P(BadInput, LandmarkMatrix, ::testing::ValuesIn(landmarkCases()), caseName);

}  // namespace
}  // namespace aam25d
