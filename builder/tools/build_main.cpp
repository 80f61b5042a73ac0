// aam25d-build: annotated stereo (multi-camera) captures -> metric 3D PDM -> model file.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "builder/shape_model_builder.h"
#include "builder/stereo_shapes.h"
#include "calib/calibration_io.h"
#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/error.h"
#include "common/model_file.h"
#include "common/pdm.h"

namespace {

using namespace aam25d;

const char* const kUsage =
    R"(usage: aam25d-build --stereo DIR DIR [DIR...] [--stereo ...] --calib RIG.yml -o MODEL
  --stereo DIRS      one folder per rig camera (calibration order), images with landmark files
                     (.pts/.json/.dat/.asf, same stem) beside them; repeat per capture session
  --calib FILE       rig calibration written by aam25d-calib
  -o FILE            model file to write (written to a temporary file, then renamed)
  --variance F       shape variance fraction to keep (default 0.95)
  --max-modes N      at most N shape modes
  --partial-frames   keep frames seen by at least two cameras when folders hold different frames
  --report FILE      also write the triangulation and model statistics as JSON
  --robust-scale PX  Cauchy loss scale of the triangulation with 3+ views (default 0: least
                     squares)
  --slide-factor F   a contour landmark's view slides when it disagrees with the most frontal
                     view by more than F times the frame's RMS on the fixed landmarks (default 3)
)";

int run(int argc, char** argv) {
  ArgList args(argc, argv);
  std::vector<std::vector<std::string>> sessions;
  std::string calib_path, out_path, report_path;
  ShapePcaOptions pca;
  StereoShapeOptions stereo;
  while (!args.empty()) {
    const std::string a = args.next();
    if (a == "--stereo")
      sessions.push_back(args.values(a, 2));
    else if (a == "--calib")
      calib_path = args.value(a);
    else if (a == "-o" || a == "--output")
      out_path = args.value(a);
    else if (a == "--variance")
      pca.variance_fraction = args.number(a);
    else if (a == "--max-modes")
      pca.max_modes = args.integer(a);
    else if (a == "--partial-frames")
      stereo.allow_partial_frames = true;
    else if (a == "--report")
      report_path = args.value(a);
    else if (a == "--robust-scale")
      stereo.triangulation.robust_scale_px = args.number(a);
    else if (a == "--slide-factor")
      stereo.contour_slide_factor = args.number(a);
    else if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else
      throw UsageError("unknown argument '" + a + "'");
  }
  if (sessions.empty()) throw UsageError("give at least one --stereo session");
  if (calib_path.empty()) throw UsageError("--calib is required");
  if (out_path.empty()) throw UsageError("-o is required");
  if (!(pca.variance_fraction > 0 && pca.variance_fraction <= 1))
    throw UsageError("--variance must lie in (0, 1]");

  const Rig rig = readRig(calib_path);
  StereoShapeReport tri = triangulateSessions(rig, sessions, stereo);
  for (const std::string& w : tri.warnings) std::cerr << "aam25d-build: warning: " << w << "\n";
  if (tri.kept.size() < 2)
    throw Error("only " + std::to_string(tri.kept.size()) +
                " frame(s) triangulated: a shape model needs at least two");

  std::vector<Points3> shapes;
  for (const TriangulatedFrame& f : tri.kept) shapes.push_back(f.points);
  ShapeModelBuild build = buildShapeModel(shapes, rig.cameras[0], tri.scheme, pca);
  const Model& model = build.model;

  const std::vector<bool> all(tri.landmark_count, true);
  const std::vector<bool> contour = contourLandmarks(tri.scheme, tri.landmark_count);
  std::vector<bool> inner(contour.size());
  for (size_t i = 0; i < contour.size(); ++i) inner[i] = !contour[i];
  const double rms_all = reprojectionRms(tri.kept, all);
  const double rms_inner = reprojectionRms(tri.kept, inner);
  const double rms_contour = reprojectionRms(tri.kept, contour);
  const double raw_all = allObservationsRms(tri.kept, all);
  const double raw_contour = allObservationsRms(tri.kept, contour);
  int slid = 0, observations = 0;
  for (const TriangulatedFrame& f : tri.kept) {
    slid += f.slid_observations;
    for (const auto& errors : f.view_errors_px)
      for (double e : errors) observations += std::isfinite(e);
  }
  // Per landmark, over the frames: which points triangulate worst.
  std::vector<double> landmark_rms(tri.landmark_count);
  for (int i = 0; i < tri.landmark_count; ++i) {
    std::vector<bool> one(tri.landmark_count, false);
    one[i] = true;
    landmark_rms[i] = reprojectionRms(tri.kept, one);
  }
  std::vector<int> worst(tri.landmark_count);
  for (int i = 0; i < tri.landmark_count; ++i) worst[i] = i;
  std::sort(worst.begin(), worst.end(),
            [&](int a, int b) { return landmark_rms[a] > landmark_rms[b]; });
  const double ipd = interPupillaryDistance(model);

  std::printf("frames: %zu triangulated, %zu dropped\n", tri.kept.size(), tri.dropped.size());
  for (const TriangulatedFrame& f : tri.kept)
    std::printf("  %-60s %d views  RMS %.2f px\n", f.name.c_str(), f.views, f.rms_px);
  std::printf("reprojection RMS: %.3f px all points, %.3f px inner face, %.3f px contour\n",
              rms_all, rms_inner, rms_contour);
  if (slid > 0)
    std::printf(
        "contour: %d of %d observations slid along the silhouette and were not used "
        "(RMS over every observation: %.3f px all points, %.3f px contour)\n",
        slid, observations, raw_all, raw_contour);
  std::printf("worst landmarks (1-based, RMS px):");
  for (int k = 0; k < std::min(5, tri.landmark_count); ++k)
    std::printf(" %d:%.2f", worst[k] + 1, landmark_rms[worst[k]]);
  std::printf("\n");
  std::printf("shape model: %d landmarks (%s), %d modes keep %.1f %% of the variance\n",
              model.landmark_count, model.landmark_scheme.c_str(), model.pdm.modeCount(),
              100 * model.shape_variance_kept);
  if (std::isfinite(ipd)) std::printf("mean shape inter-pupillary distance: %.1f mm\n", ipd);
  std::printf("base pose t0 = (%.1f, %.1f, %.1f) mm; %zu triangles\n", model.base_pose.t.x(),
              model.base_pose.t.y(), model.base_pose.t.z(), model.triangles.size());

  saveModel(model, out_path);
  std::printf("wrote %s\n", out_path.c_str());

  if (!report_path.empty()) {
    nlohmann::json frames = nlohmann::json::array();
    for (const TriangulatedFrame& f : tri.kept)
      frames.push_back({{"name", f.name},
                        {"views", f.views},
                        {"rms_px", f.rms_px},
                        {"reference_camera", f.reference_camera + 1},
                        {"slid_observations", f.slid_observations},
                        {"landmark_rms_px", f.point_rms_px},
                        {"landmark_view_errors_px", f.view_errors_px}});
    nlohmann::json dropped = nlohmann::json::array();
    for (const TriangulatedFrame& f : tri.dropped)
      dropped.push_back({{"name", f.name}, {"rms_px", f.rms_px}});
    nlohmann::json report = {
        {"frames", frames},
        {"dropped", dropped},
        {"rms_all_px", rms_all},
        {"rms_inner_px", rms_inner},
        {"rms_contour_px", rms_contour},
        {"rms_all_observations_px", raw_all},
        {"rms_contour_all_observations_px", raw_contour},
        {"slid_observations", slid},
        {"observations", observations},
        {"landmark_rms_px", landmark_rms},
        {"inter_pupillary_mm", std::isfinite(ipd) ? nlohmann::json(ipd) : nlohmann::json()},
        {"shape_modes", model.pdm.modeCount()},
        {"shape_variance_kept", model.shape_variance_kept},
        {"warnings", tri.warnings}};
    writeFileAtomically(report_path, [&](std::ostream& o) { o << report.dump(2) << "\n"; });
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return aam25d::runTool("aam25d-build", kUsage, [&] { return run(argc, argv); });
}
