// aam25d-inspect: what a model file holds, as text or JSON.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "builder/model_pictures.h"
#include "common/cli.h"
#include "common/eigen_json.h"
#include "common/error.h"
#include "common/landmark_schemes.h"
#include "common/model_file.h"
#include "common/model_levels.h"
#include "common/model_summary.h"
#include "common/pdm.h"

namespace {

using namespace aam25d;
using Json = nlohmann::json;

const char* const kUsage =
    "usage: aam25d-inspect MODEL [--json] [--pictures DIR]\n"
    "  --json          machine-readable summary\n"
    "  --pictures DIR  write shape_modes.png (figure 2 of the paper), mean_appearance.png,\n"
    "                  appearance_mode_K.png and the mean 3D mesh as mean_shape.obj / .ply\n";

void printSummary(const std::string& path, const Model& m) {
  std::printf("%s\n", path.c_str());
  std::printf("  format %s, written by aam25d %s on %s\n", m.format_version.c_str(),
              m.tool_version.c_str(), m.created.c_str());
  std::printf("  landmarks: %d (%s), training shapes: %d\n", m.landmark_count,
              m.landmark_scheme.c_str(), m.training_shapes);
  const Eigen::VectorXd& variances = m.is2d() ? m.pdm2d.variances : m.pdm.variances;
  std::printf("  %s shape modes: %d, keeping %.1f %% of the variance; std dev (%s):",
              m.is2d() ? "2D AAM:" : "metric 3D PDM:", m.shapeModeCount(),
              100 * m.shape_variance_kept, m.is2d() ? "px" : "mm");
  for (Eigen::Index i = 0; i < variances.size() && i < 8; ++i)
    std::printf(" %.2f", std::sqrt(variances[i]));
  std::printf("%s\n", variances.size() > 8 ? " ..." : "");
  const double ipd = interPupillaryDistance(m);
  if (std::isfinite(ipd)) std::printf("  mean shape inter-pupillary distance: %.1f mm\n", ipd);
  if (m.is2d()) {
    std::printf("  trained on %dx%d images (a 2D model fits images of any size)\n", m.camera.width,
                m.camera.height);
  } else {
    std::printf("  camera: %dx%d, fx %.1f fy %.1f cx %.1f cy %.1f, %ld distortion coefficients\n",
                m.camera.width, m.camera.height, m.camera.K(0, 0), m.camera.K(1, 1),
                m.camera.K(0, 2), m.camera.K(1, 2), static_cast<long>(m.camera.D.size()));
    std::printf("  base pose: t0 = (%.1f, %.1f, %.1f) mm\n", m.base_pose.t.x(), m.base_pose.t.y(),
                m.base_pose.t.z());
  }
  std::printf("  base mesh: %zu triangles\n", m.triangles.size());
  if (m.appearance.empty())
    std::printf("  appearance: none (shape-only model)\n");
  else
    std::printf(
        "  appearance (%s, %d channel%s): %d modes keep %.1f %% of the variance of %d textures; "
        "%zu pixels in a %dx%d frame\n",
        featureName(m.features).c_str(), m.channelCount(), m.channelCount() == 1 ? "" : "s",
        m.appearance.modeCount(), 100 * m.appearance.variance_kept, m.appearance.training_textures,
        m.base_mesh.pixels.size(), m.base_mesh.width, m.base_mesh.height);
  if (m.base_mesh.band > 0)
    std::printf("  texture frames include a band of %.1f px (finest frame) outside the outline\n",
                m.base_mesh.band);
  for (size_t i = 0; i < m.coarse_levels.size(); ++i)
    std::printf("  coarse-to-fine %s\n", coarseLevelSummary(m, i).c_str());
  for (const auto& [detector, r] : m.box_relations)
    std::printf(
        "  %s detector box: landmarks at (%+.3f, %+.3f) box widths from its centre, "
        "%.3f box widths wide\n",
        detector.c_str(), r[0], r[1], r[2]);
  if (!m.extra_records.empty())
    std::printf("  %zu record(s) from a newer minor version kept as is\n", m.extra_records.size());
}

int run(int argc, char** argv) {
  ArgList args(argc, argv);
  std::string path;
  bool json = false;
  std::string pictures;
  while (!args.empty()) {
    const std::string a = args.next();
    if (a == "--json")
      json = true;
    else if (a == "--pictures")
      pictures = args.value(a);
    else if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else if (a.rfind("--", 0) == 0)
      throw UsageError("unknown option '" + a + "'");
    else if (path.empty())
      path = a;
    else
      throw UsageError("give one model file");
  }
  if (path.empty()) throw UsageError("give a model file");
  const Model model = loadModel(path);
  if (json)
    std::cout << modelSummaryJson(model).dump(2) << "\n";
  else
    printSummary(path, model);
  if (!pictures.empty() && model.is2d())
    throw Error(path, "--pictures draws the 3D PDM; this is a 2D AAM");
  if (!pictures.empty())
    for (const std::string& f : writeModelPictures(model, pictures))
      std::cerr << "wrote " << f << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  aam25d::exitOnVersionFlag("aam25d-inspect", argc, argv);
  return aam25d::runTool("aam25d-inspect", kUsage, [&] { return run(argc, argv); });
}
