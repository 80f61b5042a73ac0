// aam25d-synth: writes synthetic stereo captures (chessboards, faces, exact truth) for the demo
// and for tests, from the canonical face mesh the repository carries.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "calib/calibration_io.h"
#include "common/cli.h"
#include "common/error.h"
#include "datasets/synthetic_captures.h"
#include "datasets/synthetic_face.h"

namespace {

void usage(std::ostream& os) {
  os << "usage: aam25d-synth -o DIR [--faces N] [--boards N] [--cameras 2|3] [--noise PX]\n"
        "                    [--seed S] [--modes K] [--no-distortion] [--no-board-images]\n"
        "                    [--mesh OBJ]\n"
        "Writes DIR/calib/camI/board_NNN.png, DIR/faces/camI/face_NNN.{png,pts}, DIR/texture.png\n"
        "and DIR/truth.json (rig, shape model, true 3D and 2D landmarks, head poses), and\n"
        "DIR/rig_truth.yml (the exact rig in aam25d-calib's format).\n"
        "  --noise PX   landmark noise of the .pts files, pixels (default 0.5)\n"
        "  --mesh OBJ   default " AAM25D_DATA_DIR
        "/canonical_face_model.obj\n"
        "  --no-board-images  draw the board views but write no chessboard images (builds\n"
        "               against rig_truth.yml need none; the faces are the same)\n";
}

int parseInt(const std::string& flag, const std::string& value) {
  char* end = nullptr;
  const long v = std::strtol(value.c_str(), &end, 10);
  if (value.empty() || *end != '\0')
    throw aam25d::Error(flag + " expects an integer, got '" + value + "'");
  return static_cast<int>(v);
}

double parseDouble(const std::string& flag, const std::string& value) {
  char* end = nullptr;
  const double v = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0')
    throw aam25d::Error(flag + " expects a number, got '" + value + "'");
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  aam25d::exitOnVersionFlag("aam25d-synth", argc, argv);
  try {
    aam25d::SyntheticCaptureParams params;
    std::string out_dir;
    std::string mesh_path = AAM25D_DATA_DIR "/canonical_face_model.obj";
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw aam25d::Error(arg + " needs a value");
        return argv[++i];
      };
      if (arg == "-h" || arg == "--help") {
        usage(std::cout);
        return 0;
      } else if (arg == "-o" || arg == "--out") {
        out_dir = value();
      } else if (arg == "--faces") {
        params.num_faces = parseInt(arg, value());
      } else if (arg == "--boards") {
        params.num_board_views = parseInt(arg, value());
      } else if (arg == "--no-board-images") {
        params.board_images = false;
      } else if (arg == "--cameras") {
        params.num_cameras = parseInt(arg, value());
        if (params.num_cameras != 2 && params.num_cameras != 3) {
          throw aam25d::Error("--cameras must be 2 or 3");
        }
      } else if (arg == "--noise") {
        params.landmark_noise_px = parseDouble(arg, value());
      } else if (arg == "--seed") {
        params.seed = static_cast<unsigned>(parseInt(arg, value()));
      } else if (arg == "--modes") {
        params.num_shape_modes = parseInt(arg, value());
      } else if (arg == "--no-distortion") {
        params.distortion = 0.0;
      } else if (arg == "--mesh") {
        mesh_path = value();
      } else {
        usage(std::cerr);
        throw aam25d::Error("unknown argument '" + arg + "'");
      }
    }
    if (out_dir.empty()) {
      usage(std::cerr);
      throw aam25d::Error("-o DIR is required");
    }
    const aam25d::TexturedMesh mesh = aam25d::loadCanonicalFaceMesh(mesh_path);
    const aam25d::SyntheticCaptureTruth truth = aam25d::generateSyntheticCaptures(
        out_dir, params, mesh, cv::Mat(), [](int done, int total) {
          std::fprintf(stderr, "\rrendering %d/%d", done, total);
          if (done == total) std::fprintf(stderr, "\n");
        });
    // The exact rig, in the calibration format, for builds against a known rig.
    aam25d::writeRig(out_dir + "/rig_truth.yml", truth.rig);
    std::cout << "wrote " << truth.boards.size() << " board views and " << truth.faces.size()
              << " faces x " << truth.rig.size() << " cameras to " << out_dir << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "aam25d-synth: " << e.what() << "\n";
    return 1;
  }
}
