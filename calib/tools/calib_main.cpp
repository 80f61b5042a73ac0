// aam25d-calib: chessboard calibration of one camera, or of a stereo (or multi-camera) rig from
// image folders whose frames pair by the trailing number of the file name. Writes an OpenCV
// FileStorage YAML file.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "calib/calibration_io.h"
#include "calib/rig_calibration.h"
#include "common/cli.h"
#include "common/error.h"
#include "datasets/image_folder.h"

namespace {

constexpr const char* kUsage =
    "usage: aam25d-calib --left DIR --right DIR [--cam DIR]... -o rig.yml\n"
    "       aam25d-calib --cam DIR [--cam DIR]... -o rig.yml\n"
    "                    [--board 9x6] [--square 25] [--partial] [--fix-k3] [--fix-aspect]\n"
    "                    [--zero-tangent] [--no-refine]\n"
    "  --left DIR, --right DIR  camera 1 and camera 2 image folders\n"
    "  --cam DIR                a further camera (repeatable; the first is camera 1 without\n"
    "                           --left). One --cam alone: a single camera's intrinsics, the same\n"
    "                           file with one camera (K1 D1 R1 T1 image_size rms camera_rms), for\n"
    "                           aam25d-fit --camera\n"
    "  --board CxR              inner corners of the chessboard (default 9x6)\n"
    "  --square MM              square side in mm (default 25); translations use this unit\n"
    "  -o, --output FILE        calibration file to write (YAML)\n"
    "  --partial                keep frames missing in some folders instead of failing\n"
    "Images pair across folders by the trailing number of the file name (left01.jpg ~\n"
    "right01.jpg, 'Calibratie 1_L_137.jpg' ~ 'Calibratie 1_M_137.jpg').\n";

struct UsageError {
  std::string message;
};

struct Options {
  std::string left, right, output;
  std::vector<std::string> cams;
  bool partial = false;
  aam25d::CalibrationParams params;
};

Options parse(int argc, char** argv) {
  Options opt;
  auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc) throw UsageError{std::string(argv[i]) + " needs a value"};
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      std::exit(0);
    } else if (a == "--left") {
      opt.left = value(i);
    } else if (a == "--right") {
      opt.right = value(i);
    } else if (a == "--cam") {
      opt.cams.push_back(value(i));
    } else if (a == "-o" || a == "--output") {
      opt.output = value(i);
    } else if (a == "--board") {
      const std::string v = value(i);
      int w = 0, h = 0;
      char x = 0, extra = 0;
      if (std::sscanf(v.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') ||
          w < 2 || h < 2)
        throw UsageError{"--board expects inner corners as COLSxROWS, e.g. 9x6 (got '" + v + "')"};
      opt.params.board = cv::Size(w, h);
    } else if (a == "--square") {
      const std::string v = value(i);
      char* end = nullptr;
      const double s = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(s > 0) || !std::isfinite(s))
        throw UsageError{"--square expects a positive size in mm (got '" + v + "')"};
      opt.params.square_mm = s;
    } else if (a == "--partial") {
      opt.partial = true;
    } else if (a == "--fix-k3") {
      opt.params.fix_k3 = true;
    } else if (a == "--fix-aspect") {
      opt.params.fix_aspect = true;
    } else if (a == "--zero-tangent") {
      opt.params.zero_tangent = true;
    } else if (a == "--no-refine") {
      opt.params.joint_refinement = false;
    } else {
      throw UsageError{"unknown argument '" + a + "'"};
    }
  }
  if (opt.output.empty()) throw UsageError{"no output file given (-o rig.yml)"};
  return opt;
}

void printReport(const std::vector<aam25d::FrameGroup>& groups,
                 const std::vector<std::string>& dirs, const aam25d::CalibrationReport& rep,
                 const aam25d::Rig& rig) {
  if (dirs.size() == 1)
    std::printf("images: %zu, one camera\n", groups.size());
  else
    std::printf("frames paired: %zu, cameras: %zu\n", groups.size(), dirs.size());
  for (size_t c = 0; c < dirs.size(); ++c) {
    std::printf("camera %zu (%s): %d views, mono RMS %.3f px", c + 1, dirs[c].c_str(),
                rep.mono_views[c], rep.mono_rms[c]);
    if (c > 0)
      std::printf(", stereo with camera 1: %d views, RMS %.3f px", rep.stereo_views[c],
                  rep.stereo_rms[c]);
    std::printf(", final RMS %.3f px\n", rep.camera_rms[c]);
    const auto& K = rig.cameras[c].K;
    const auto& D = rig.cameras[c].D;
    std::printf("  fx %.2f fy %.2f cx %.2f cy %.2f  D", K(0, 0), K(1, 1), K(0, 2), K(1, 2));
    for (int i = 0; i < D.size(); ++i) std::printf(" %.4f", D[i]);
    std::printf("\n");
  }
  std::printf("per-view RMS (px):\n");
  for (size_t f = 0; f < groups.size(); ++f) {
    std::printf("  frame %-8s", groups[f].key.c_str());
    for (size_t c = 0; c < dirs.size(); ++c) {
      const double v = rep.view_rms[c][f];
      if (std::isnan(v))
        std::printf("      -");
      else
        std::printf(" %6.3f", v);
    }
    std::printf("\n");
  }
  for (size_t a = 0; a < rig.size(); ++a) {
    for (size_t b = a + 1; b < rig.size(); ++b) {
      // Distance between camera centres (C = -R^T t in camera 1's frame).
      const Eigen::Vector3d ca = -rig.poses[a].R.transpose() * rig.poses[a].t;
      const Eigen::Vector3d cb = -rig.poses[b].R.transpose() * rig.poses[b].t;
      std::printf("baseline camera %zu - camera %zu: %.2f mm\n", a + 1, b + 1, (ca - cb).norm());
    }
  }
  if (!rep.skipped.empty()) {
    std::printf("skipped (%zu):\n", rep.skipped.size());
    for (const auto& s : rep.skipped) {
      std::printf("  frame %s", groups[s.frame].key.c_str());
      if (s.camera >= 0) std::printf(" camera %d", s.camera + 1);
      std::printf(": %s", s.reason.c_str());
      for (const auto& f : s.files) std::printf(" ['%s']", f.c_str());
      std::printf("\n");
    }
  }
  for (const auto& w : rep.warnings) std::printf("warning: %s\n", w.c_str());
  std::printf("overall RMS %.3f px%s\n", rep.rms, rep.refined ? " (jointly refined)" : "");
}

}  // namespace

int main(int argc, char** argv) {
  aam25d::exitOnVersionFlag("aam25d-calib", argc, argv);
  aam25d::prepareToolProcess();  // write errors reported, temporaries removed on SIGINT
  Options opt;
  try {
    opt = parse(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "aam25d-calib: " << e.message << "\n" << kUsage;
    return 2;
  }
  std::vector<std::string> dirs;
  if (!opt.left.empty()) dirs.push_back(opt.left);
  if (!opt.right.empty()) dirs.push_back(opt.right);
  dirs.insert(dirs.end(), opt.cams.begin(), opt.cams.end());
  if (dirs.empty()) {
    std::cerr << "aam25d-calib: no camera folder given (--cam DIR, or --left DIR --right DIR)\n"
              << kUsage;
    return 2;
  }
  if (!opt.left.empty() != !opt.right.empty()) {
    std::cerr << "aam25d-calib: --left and --right come together (one camera: --cam DIR)\n"
              << kUsage;
    return 2;
  }
  try {
    const std::filesystem::path parent = std::filesystem::path(opt.output).parent_path();
    if (!parent.empty() && !std::filesystem::is_directory(parent))
      throw aam25d::Error(opt.output, "the output folder does not exist");
    std::vector<std::string> warnings;
    const std::vector<aam25d::FrameGroup> groups = aam25d::pairFrames(dirs, opt.partial, &warnings);
    for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
    std::vector<std::vector<std::string>> frames;
    for (const auto& g : groups) frames.push_back(g.images);
    aam25d::CalibrationReport report;
    const aam25d::Rig rig = aam25d::calibrateRig(frames, opt.params, &report);
    // Camera labels in the report are the folders as given.
    printReport(groups, dirs, report, rig);
    aam25d::writeRig(opt.output, rig);
    std::printf("wrote %s\n", opt.output.c_str());
  } catch (const std::exception& e) {
    std::cerr << "aam25d-calib: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
