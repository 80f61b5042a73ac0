// aam25d-build's run: the options, the shape sources, the appearance, the prior weight, the file.
#include "builder/tools/build_tool.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "builder/aam2d_builder.h"
#include "builder/appearance_builder.h"
#include "builder/contour_landmarks.h"
#include "builder/expression_shapes.h"
#include "builder/model_plausibility.h"
#include "builder/monocular_textures.h"
#include "builder/multiview_reconstruction.h"
#include "builder/nrsfm.h"
#include "builder/photograph_textures.h"
#include "builder/prior_selection.h"
#include "builder/shape_model_builder.h"
#include "builder/stereo_shapes.h"
#include "builder/training_fits.h"
#include "calib/calibration_io.h"
#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/eigen_json.h"
#include "common/error.h"
#include "common/model_file.h"
#include "common/model_levels.h"
#include "common/pdm.h"
#include "common/statistics.h"
#include "datasets/image_folder.h"
#include "fitter/types.h"

namespace {

using namespace aam25d;

const char* const kUsage = R"(usage:
  aam25d-build --stereo DIR DIR [DIR...] [--stereo ...] --calib RIG.yml -o MODEL [options]
  aam25d-build --multiview DIR [--views 1,3,4,5] [--focal PX] [--ipd MM] -o MODEL [options]
  aam25d-build --2d DIR [--2d DIR...] [--nrsfm [em-ppca] | --pdm3d MODEL] -o MODEL [options]
sources of 3D shapes:
  --stereo DIRS      one folder per rig camera (calibration order), images with landmark files
                     (.pts/.json/.dat/.asf, same stem) beside them; repeat per capture session
  --calib FILE       rig calibration written by aam25d-calib
  --multiview DIR    a monocular set with several views per person (the IMM layout NN-K?.jpg):
                     views of one person are one rigid face under unknown poses, reconstructed
                     by bundle adjustment with a shared focal length
  --views LIST       the view numbers that show the neutral face (default 1,3,4,5)
  --expressions on|off  with --multiview: lift each person's other views (IMM 2 and 6: a smile,
                     an expression) onto 3D at the depths of their reconstructed face, as more
                     training shapes, so the PDM has expression modes (default on)
  --focal PX         the known focal length (default: estimated)
  --ipd MM           metric scale prior: mean inter-pupillary distance (default 63)
  --2d DIR           a standard 2D AAM (Matthews and Baker 2004, the paper's PO/SIC 2D baseline)
                     from the annotated images in DIR (repeatable); fit it with
                     aam25d-fit --algorithm po2d|sic2d
  --nrsfm [METHOD]   with --2d: also recover the combined 2D+3D AAM's 3D shapes (Matthews, Xiao
                     and Baker 2007) from the training shapes by non-rigid structure from motion,
                     then Procrustes and PCA; METHOD em-ppca (Torresani et al. 2008, the default
                     and only one); fit with aam25d-fit --algorithm po2d3d|sic2d3d
  --nrsfm-modes K    the deformation modes NRSfM recovers besides the mean (default 4)
  --pdm3d MODEL      with --2d: take a 2.5D model's metric PDM (same landmarks) as the 2D+3D
                     AAM's 3D shapes instead of NRSfM
options:
  -o FILE            model file to write (written to a temporary file, then renamed)
  --monocular DIR    more annotated images taken with the model's camera: the 3D PDM is fitted
                     to their landmarks and their textures join the appearance model (repeatable;
                     a --multiview folder is always used whole)
  --photos DIR       annotated photographs of any size and camera (repeatable): the 3D PDM is
                     fitted to each one's landmarks with its focal length unknown (a pinhole
                     centred on the image, under a log-normal prior around a 60 degree field of
                     view), and its texture, warped by the fitted mesh, joins the appearance
                     model. A photograph without landmarks, with another point count, that does
                     not decode, or whose fit is implausible is named and left out; a folder
                     with no usable photograph is an error. The PDM comes from --multiview or
                     --stereo, and from the photographs too (--photo-shapes)
  --anchors SD|off   with --photos: the model's default for aam25d-fit --anchors, dlib's points
                     kept as soft constraints through its fits with this deviation (a share of
                     dlib's outer-eye-corner distance; default 0.01: on 113 held-out AFW
                     photographs ESFA's AUC@0.08 is 0.402 with them and 0.234 without,
                     docs/results/exp9-wild.md); off: none
  --photo-shapes on|off  with --photos: each photograph's landmarks, lifted onto 3D at the depths
                     of its fit, join the PDM's training shapes, and the photographs are fitted
                     again by that PDM (default on): identity, expression and outline from the
                     photographs, depth from the lab's shapes
  --contour-slide on|off  2.5D models: on gives the jaw line's points curves across the
                     cheeks along which the fitter slides them to the silhouette of the face's
                     pose (format 1.11, common/contour_slide.h); default off, fixed points: the
                     slide ties on IMM's unseen persons (79.4 against 78.9 % within 7.5 px) and
                     on AFW (AUC 0.416 both), docs/results/exp7-unseen.md
  --fits FILE        write the monocular fits (p, pose, RMS per image) as JSON: the ground truth
                     of the fitting experiments
  --variance F       shape variance fraction to keep (default 0.95)
  --max-modes N      at most N shape modes
  --mesh-width PX    texture frame width (default: the mesh holds about 25,000 pixels; 6,000
                     for --features dsift, whose channels are pooled over 2 image pixels)
  --band F           the texture frame also holds a band outside the landmarks' outline, F times
                     the mean face's width wide, warped with the outline's triangles: the
                     contour's edge against the background, which aam25d-fit's per-sample
                     noise weighs by how much it varied in the training fits (default 0.05;
                     with --2d 0: a 2D AAM holds no such variances)
  --levels LIST|none the coarse-to-fine fit's coarser levels, their texture frame pixel counts
                     coarsest first (default 2500,8000; the finest holds about 25,000); each
                     learned from images smoothed for its resolution; none: one level
  --features TYPE    what the appearance model describes: grey (grey levels, the paper's),
                     igo (image gradient orientations, 2 channels) or dsift (dense SIFT of one
                     spatial bin, 8 orientation channels; the finest level 6,000 pixels)
                     (default grey)
  --texture-variance F  appearance variance fraction to keep (default 0.95)
  --max-texture-modes N at most N appearance modes
  --texture-pca M    how the texture PCA finds its modes: gram (exact, through the N x N Gram
                     matrix: N^2 memory, N^3 time), randomized (randomised subspace iteration on
                     the streamed textures: memory linear in N, and a measured bound on the
                     variance it misses, printed) or auto (default: gram up to 8,000 textures)
  --shape-only       skip the appearance model
  --prior W|auto     the MAP fit's default prior weight stored in the model (aam25d-fit --prior);
                     auto (default): chosen by fitting held-out training persons (3 folds of the
                     persons; needs at least 6)
  --partial-frames   keep frames seen by at least two cameras when folders hold different frames
  --report FILE      also write the triangulation and model statistics as JSON
  --robust-scale PX  Cauchy loss scale of the triangulation with 3+ views (default 0: least
                     squares)
  --slide-factor F   a contour landmark's view slides when it disagrees with the most frontal
                     view by more than F times the frame's RMS on the fixed landmarks (default 3)
)";

struct Options {
  std::vector<std::vector<std::string>> sessions;
  std::string calib_path, multiview_dir, out_path, report_path, fits_path;
  std::vector<int> views = {1, 3, 4, 5};
  bool lift_expressions = true;  // --expressions
  std::vector<std::string> monocular_dirs;
  std::vector<std::string> photo_dirs;  // --photos
  bool photo_shapes = true;             // --photo-shapes
  bool contour_slide = false;           // --contour-slide
  double photo_anchor_sd = 0.01;        // --anchors (with --photos; 0: off)
  std::vector<std::string> dirs_2d;
  std::string nrsfm_method;  // with --2d: recover shape3d by NRSfM ("em-ppca")
  int nrsfm_modes = 4;
  std::string pdm3d_path;  // with --2d: shape3d from this 2.5D model's PDM
  MultiviewOptions multiview;
  ShapePcaOptions pca;
  StereoShapeOptions stereo;
  AppearanceOptions appearance;
  std::optional<double> band;  // unset: the model kind's default (2.5D 0.05, 2D none)
  PdmFitOptions fit;
  bool shape_only = false;
  std::optional<double> prior_weight;  // unset: auto
};

// An on|off option's value.
bool onOff(ArgList& args, const std::string& name) {
  const std::string v = args.value(name);
  if (v != "on" && v != "off") throw UsageError(name + " expects on or off, got '" + v + "'");
  return v == "on";
}

std::vector<int> parseViews(const std::string& text) {
  std::vector<int> views;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    try {
      size_t used = 0;
      const int v = std::stoi(item, &used);
      if (used != item.size() || v < 1) throw std::invalid_argument(item);
      views.push_back(v);
    } catch (const std::exception&) {
      throw UsageError("--views expects view numbers like 1,3,4,5 (got '" + text + "')");
    }
  }
  if (views.size() < 2) throw UsageError("--views needs at least two views");
  return views;
}

// "2500,8000" (coarsest first, increasing) or "none".
std::vector<int> parseLevels(const std::string& text) {
  if (text == "none") return {};
  std::vector<int> pixels;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    try {
      size_t used = 0;
      const int n = std::stoi(item, &used);
      if (used != item.size() || n < 100 || n > 10'000'000 ||
          (!pixels.empty() && n <= pixels.back()))
        throw std::invalid_argument(item);
      pixels.push_back(n);
    } catch (const std::exception&) {
      throw UsageError(
          "--levels expects increasing pixel counts of at least 100 like 2500,8000, "
          "or none (got '" +
          text + "')");
    }
  }
  if (pixels.empty()) throw UsageError("--levels expects pixel counts like 2500,8000, or none");
  return pixels;
}

Options parse(int argc, char** argv) {
  bool anchors_given = false;
  ArgList args(argc, argv);
  Options o;
  while (!args.empty()) {
    const std::string a = args.next();
    if (a == "--stereo")
      o.sessions.push_back(args.values(a, 2));
    else if (a == "--calib")
      o.calib_path = args.value(a);
    else if (a == "--multiview")
      o.multiview_dir = args.value(a);
    else if (a == "--views")
      o.views = parseViews(args.value(a));
    else if (a == "--expressions")
      o.lift_expressions = onOff(args, a);
    else if (a == "--focal")
      o.multiview.focal_px = args.number(a);
    else if (a == "--ipd")
      o.multiview.inter_pupillary_mm = args.number(a);
    else if (a == "--2d")
      o.dirs_2d.push_back(args.value(a));
    else if (a == "--nrsfm") {
      o.nrsfm_method = !args.empty() && args.peek().rfind("-", 0) != 0 ? args.next() : "em-ppca";
      if (o.nrsfm_method != "em-ppca")
        throw UsageError("--nrsfm: unknown method '" + o.nrsfm_method + "' (expected em-ppca)");
    } else if (a == "--nrsfm-modes")
      o.nrsfm_modes = args.integer(a);
    else if (a == "--pdm3d")
      o.pdm3d_path = args.value(a);
    else if (a == "--monocular")
      o.monocular_dirs.push_back(args.value(a));
    else if (a == "--photos")
      o.photo_dirs.push_back(args.value(a));
    else if (a == "--photo-shapes")
      o.photo_shapes = onOff(args, a);
    else if (a == "--contour-slide")
      o.contour_slide = onOff(args, a);
    else if (a == "--anchors") {
      const std::string v = args.value(a);
      char* end = nullptr;
      const double sd = v == "off" ? 0 : std::strtod(v.c_str(), &end);
      if (v != "off" && (v.empty() || *end || !(sd > 0 && sd <= 1)))
        throw UsageError("--anchors expects off or a share in (0, 1], got '" + v + "'");
      o.photo_anchor_sd = sd;
      anchors_given = true;
    } else if (a == "--fits")
      o.fits_path = args.value(a);
    else if (a == "-o" || a == "--output")
      o.out_path = args.value(a);
    else if (a == "--variance")
      o.pca.variance_fraction = args.number(a);
    else if (a == "--max-modes")
      o.pca.max_modes = args.integer(a);
    else if (a == "--partial-frames")
      o.stereo.allow_partial_frames = true;
    else if (a == "--report")
      o.report_path = args.value(a);
    else if (a == "--mesh-width")
      o.appearance.mesh_width = args.integer(a);
    else if (a == "--band") {
      const double band = args.number(a);
      if (!(band >= 0 && band <= 0.5)) {
        char got[32];
        std::snprintf(got, sizeof got, "%g", band);
        throw UsageError("--band expects a fraction of the face width in [0, 0.5], got " +
                         std::string(got));
      }
      o.band = band;
    } else if (a == "--levels")
      o.appearance.coarse_levels = coarseLevelsOf(parseLevels(args.value(a)));
    else if (a == "--features") {
      const std::string v = args.value(a);
      const std::optional<FeatureType> type = featureTypeNamed(v);
      if (!type)
        throw UsageError("--features expects one of " + featureNames() + ", got '" + v + "'");
      o.appearance.features = *type;
    } else if (a == "--texture-variance")
      o.appearance.pca.variance_fraction = args.number(a);
    else if (a == "--max-texture-modes")
      o.appearance.pca.max_modes = args.integer(a);
    else if (a == "--texture-pca") {
      const std::string v = args.value(a);
      try {
        o.appearance.pca.method = texturePcaMethodFromName(v);
      } catch (const Error&) {
        throw UsageError("--texture-pca expects auto, gram or randomized, got '" + v + "'");
      }
    } else if (a == "--shape-only")
      o.shape_only = true;
    else if (a == "--prior") {
      const std::string v = args.value(a);
      if (v != "auto") {
        char* end = nullptr;
        const double w = std::strtod(v.c_str(), &end);
        if (v.empty() || *end || !isValidPriorWeight(w))
          throw UsageError("--prior expects auto or a finite number >= 0, got '" + v + "'");
        o.prior_weight = w;
      }
    } else if (a == "--robust-scale")
      o.stereo.triangulation.robust_scale_px = args.number(a);
    else if (a == "--slide-factor")
      o.stereo.contour_slide_factor = args.number(a);
    else if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      std::exit(0);
    } else
      throw UsageError("unknown argument '" + a + "'");
  }
  const int sources = !o.sessions.empty() + !o.multiview_dir.empty() + !o.dirs_2d.empty();
  if (sources != 1)
    throw UsageError("give --stereo sessions, one --multiview folder or --2d folders");
  if (!o.dirs_2d.empty() &&
      (o.shape_only || !o.monocular_dirs.empty() || !o.photo_dirs.empty() || !o.fits_path.empty()))
    throw UsageError("--2d takes no --shape-only, --monocular, --photos or --fits");
  if (o.photo_dirs.empty() && anchors_given)
    throw UsageError("--anchors sets a model's default for photographs: it needs --photos");
  if ((!o.nrsfm_method.empty() || !o.pdm3d_path.empty()) && o.dirs_2d.empty())
    throw UsageError("--nrsfm and --pdm3d give a 2D model its 3D shapes: they need --2d");
  if (!o.nrsfm_method.empty() && !o.pdm3d_path.empty())
    throw UsageError("give --nrsfm or --pdm3d, not both");
  if (o.nrsfm_modes < 1 || o.nrsfm_modes > 20) throw UsageError("--nrsfm-modes must be in 1..20");
  if (!o.sessions.empty() && o.calib_path.empty()) throw UsageError("--stereo needs --calib");
  if (o.out_path.empty()) throw UsageError("-o is required");
  if (o.band) o.appearance.band = *o.band;  // the 2D build takes its own default (run2d)
  if (!(o.pca.variance_fraction > 0 && o.pca.variance_fraction <= 1))
    throw UsageError("--variance must lie in (0, 1]");
  if (!(o.appearance.pca.variance_fraction > 0 && o.appearance.pca.variance_fraction <= 1))
    throw UsageError("--texture-variance must lie in (0, 1]");
  if (o.multiview.focal_px && !(*o.multiview.focal_px > 0)) throw UsageError("--focal must be > 0");
  if (!(o.multiview.inter_pupillary_mm > 0)) throw UsageError("--ipd must be > 0");
  return o;
}

// An annotated image of a source and the person (index into ShapeSource::persons) it shows,
// -1 for none (--monocular images).
struct SourceImage {
  std::string path;
  int person = -1;
};

// What a source of 3D shapes hands to the rest of the build.
struct ShapeSource {
  ShapeModelBuild build;
  std::vector<Points3> shapes;         // the training shapes (camera-1 frame)
  std::vector<int> shape_persons;      // per shape, the person (index into persons) it shows
  std::vector<std::string> persons;    // multiview: each person's label (IMM "NN")
  std::vector<TextureSample> samples;  // textures that come with the source (stereo views)
  // Multiview: every annotated image of the folder, with the person it shows, for the PDM fits
  // that give their meshes (the monocular step). Read once, here, where the folder is.
  std::vector<SourceImage> images;
  std::vector<std::string> warnings;
  nlohmann::json report;
};

ShapeSource fromStereo(const Options& o) {
  const Rig rig = readRig(o.calib_path);
  StereoShapeReport tri = triangulateSessions(rig, o.sessions, o.stereo);
  for (const std::string& w : tri.warnings) std::cerr << "aam25d-build: warning: " << w << "\n";
  if (tri.kept.size() < 2)
    throw Error("only " + std::to_string(tri.kept.size()) +
                " frame(s) triangulated: a shape model needs at least two");
  std::vector<Points3> shapes;
  for (const TriangulatedFrame& f : tri.kept) shapes.push_back(f.points);
  std::vector<int> shape_persons(shapes.size());
  for (size_t i = 0; i < shapes.size(); ++i) shape_persons[i] = static_cast<int>(i);
  ShapeSource src{buildShapeModel(shapes, rig.cameras[0], tri.scheme, o.pca, o.contour_slide),
                  shapes,
                  shape_persons,
                  {},
                  {},
                  {},
                  tri.warnings,
                  {}};
  if (!o.shape_only) src.samples = stereoTextureSamples(rig, tri.kept);

  const StereoStatistics st = stereoStatistics(tri);

  std::printf("frames: %zu triangulated, %zu dropped\n", tri.kept.size(), tri.dropped.size());
  for (const TriangulatedFrame& f : tri.kept)
    std::printf("  %-60s %d views  RMS %.2f px\n", f.name.c_str(), f.views, f.rms_px);
  std::printf("reprojection RMS: %.3f px all points, %.3f px inner face, %.3f px contour\n",
              st.rms_all_px, st.rms_inner_px, st.rms_contour_px);
  if (st.slid_observations > 0)
    std::printf(
        "contour: %d of %d observations slid along the silhouette and were not used "
        "(RMS over every observation: %.3f px all points, %.3f px contour)\n",
        st.slid_observations, st.observations, st.rms_all_observations_px,
        st.rms_contour_all_observations_px);
  std::printf("worst landmarks (1-based, RMS px):");
  for (int k = 0; k < std::min(5, tri.landmark_count); ++k)
    std::printf(" %d:%.2f", st.worst_landmarks[k] + 1, st.landmark_rms_px[st.worst_landmarks[k]]);
  std::printf("\n");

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
  src.report = {{"frames", frames},
                {"dropped", dropped},
                {"rms_all_px", st.rms_all_px},
                {"rms_inner_px", st.rms_inner_px},
                {"rms_contour_px", st.rms_contour_px},
                {"rms_all_observations_px", st.rms_all_observations_px},
                {"rms_contour_all_observations_px", st.rms_contour_all_observations_px},
                {"slid_observations", st.slid_observations},
                {"observations", st.observations},
                {"landmark_rms_px", st.landmark_rms_px}};
  return src;
}

ShapeSource fromMultiview(const Options& o) {
  const std::vector<MultiviewSubject> subjects = collectMultiviewSubjects(o.multiview_dir, o.views);
  MultiviewOptions mv = o.multiview;
  const int count = static_cast<int>(subjects.at(0).views.at(0).size());
  mv.scheme =
      subjects[0].views[0].scheme.empty() ? schemeForCount(count) : subjects[0].views[0].scheme;
  const MultiviewResult r = reconstructMultiview(subjects, mv);
  std::printf(
      "multiview: %zu persons x %zu views, focal %.1f px%s, reprojection RMS %.2f px "
      "(per person median %.2f, max %.2f)\n",
      subjects.size(), o.views.size(), r.focal_px, o.multiview.focal_px ? " (given)" : "", r.rms_px,
      median(r.subject_rms_px),
      *std::max_element(r.subject_rms_px.begin(), r.subject_rms_px.end()));
  std::vector<Points3> shapes = r.shapes;
  std::vector<int> shape_persons;
  for (size_t i = 0; i < shapes.size(); ++i) shape_persons.push_back(static_cast<int>(i));
  std::vector<std::string> warnings;
  nlohmann::json lifted_report = nlohmann::json::array();
  if (o.lift_expressions) {
    const std::vector<LiftedShape> lifted = liftOtherViews(
        o.multiview_dir, o.views, subjects, r, contourLandmarks(mv.scheme, count), &warnings);
    for (const std::string& w : warnings) std::cerr << "aam25d-build: warning: " << w << "\n";
    std::vector<double> rms;
    for (const LiftedShape& l : lifted) {
      shapes.push_back(l.shape);
      shape_persons.push_back(l.subject);
      rms.push_back(l.pose_rms_px);
      lifted_report.push_back({{"image", l.image},
                               {"person", subjects[l.subject].name},
                               {"pose_rms_px", l.pose_rms_px},
                               {"pose_points", l.pose_points}});
    }
    if (!lifted.empty())
      std::printf(
          "expressions: %zu images of other views lifted onto their person's depths (pose RMS "
          "median %.2f px, max %.2f)\n",
          lifted.size(), median(rms), *std::max_element(rms.begin(), rms.end()));
  }
  ShapeSource src{buildShapeModel(shapes, r.camera, mv.scheme, o.pca, o.contour_slide),
                  shapes,
                  shape_persons,
                  {},
                  {},
                  {},
                  warnings,
                  {}};
  for (const MultiviewSubject& s : subjects) src.persons.push_back(s.name);
  for (const std::string& image : listImages(o.multiview_dir)) {
    const auto it = std::find(src.persons.begin(), src.persons.end(), multiviewPersonOf(image));
    src.images.push_back(
        {image, it == src.persons.end() ? -1 : static_cast<int>(it - src.persons.begin())});
  }
  nlohmann::json persons = nlohmann::json::array();
  for (size_t i = 0; i < subjects.size(); ++i)
    persons.push_back({{"name", subjects[i].name}, {"rms_px", r.subject_rms_px[i]}});
  src.report = {{"focal_px", r.focal_px},
                {"rms_px", r.rms_px},
                {"persons", persons},
                {"mean_ipd_mm", r.mean_ipd_mm},
                {"lifted_expressions", lifted_report}};
  return src;
}

nlohmann::json fitsJson(const std::vector<MonocularFit>& fits) {
  nlohmann::json out = nlohmann::json::array();
  for (const MonocularFit& f : fits)
    out.push_back({{"image", f.image},
                   {"landmarks", f.landmarks},
                   {"p", vectorToJson(f.fit.p)},
                   {"R", matrixToJson(f.fit.pose.R)},
                   {"t", vectorToJson(f.fit.pose.t)},
                   {"rms_px", f.fit.rms_px},
                   {"converged", f.fit.converged}});
  return out;
}

// One line per detector the build ran: the relation it measured, or that the default stays.
void printBoxRelations(const Model& model, const std::map<std::string, int>& detections) {
  for (const auto& [detector, count] : detections) {
    const auto it = model.box_relations.find(detector);
    if (it != model.box_relations.end())
      std::printf(
          "%s detector box: landmarks at (%+.3f, %+.3f) box widths from its centre, %.3f box "
          "widths wide (%d detections)\n",
          detector.c_str(), it->second[0], it->second[1], it->second[2], count);
    else
      std::printf("%s detector box: %d detections on the training images, default relation kept\n",
                  detector.c_str(), count);
  }
}

void printAppearanceSummary(const Model& model, int textures) {
  std::printf(
      "appearance (%s, %d channel%s): %d textures, %d modes keep %.1f %% of the variance; %zu "
      "pixels in a %dx%d frame\n",
      featureName(model.features).c_str(), model.channelCount(),
      model.channelCount() == 1 ? "" : "s", textures, model.appearance.modeCount(),
      100 * model.appearance.variance_kept, model.base_mesh.pixels.size(), model.base_mesh.width,
      model.base_mesh.height);
}

// --pdm3d's model, read (and refused) before the 2D model is built.
std::optional<Model> metricModelFor3dShapes(const Options& o) {
  if (o.pdm3d_path.empty()) return std::nullopt;
  Model metric = loadModel(o.pdm3d_path);
  if (metric.is2d())
    throw Error(o.pdm3d_path, "is a 2D model; --pdm3d takes a 2.5D model's metric PDM");
  return metric;
}

// The combined 2D+3D AAM's 3D shapes of a 2D model: a 2.5D model's metric PDM, or NRSfM of its
// training shapes.
void add3dShapes(const Options& o, const std::optional<Model>& metric, const Aam2dReport& rep,
                 Model* model) {
  if (metric) {
    if (metric->landmark_count != model->landmark_count ||
        metric->landmark_scheme != model->landmark_scheme)
      throw Error(o.pdm3d_path, "has " + std::to_string(metric->landmark_count) + " landmarks (" +
                                    metric->landmark_scheme + "), the 2D model " +
                                    std::to_string(model->landmark_count) + " (" +
                                    model->landmark_scheme + ")");
    model->shape3d = metric->pdm;
    model->shape3d_source = "metric";
    std::printf("3D shapes (2D+3D): the metric PDM of %s, %d modes\n", o.pdm3d_path.c_str(),
                model->shape3d.modeCount());
    return;
  }
  NrsfmOptions nrsfm;
  nrsfm.modes = o.nrsfm_modes;
  const NrsfmResult r = nrsfmEmPpca(rep.shapes, nrsfm);
  model->shape3d = affineShapeModel(r, o.pca.variance_fraction, std::max(0, o.pca.max_modes));
  model->shape3d_source = "em-ppca";
  std::printf(
      "3D shapes (2D+3D) by NRSfM (EM-PPCA): %zu shapes, %d deformation modes, %d iterations, "
      "reprojection RMS %.2f px; Procrustes + PCA: %d modes\n",
      rep.shapes.size(), nrsfm.modes, r.iterations, r.rms, model->shape3d.modeCount());
}

int run2d(const Options& o) {
  Aam2dOptions options{o.pca, o.appearance};
  options.appearance.band = o.band.value_or(aam2dAppearanceDefaults().band);
  if (!o.nrsfm_method.empty()) {  // refused before the appearance is built
    options.min_images = nrsfmMinimumFrames(o.nrsfm_modes);
    options.min_images_why = "NRSfM of " + std::to_string(o.nrsfm_modes) + " modes (--nrsfm)";
  }
  const std::optional<Model> metric = metricModelFor3dShapes(o);
  Aam2dReport rep;
  Model model = build2dModel(o.dirs_2d, options, &rep);
  if (!o.nrsfm_method.empty() || metric) add3dShapes(o, metric, rep, &model);
  for (const std::string& w : rep.warnings) std::cerr << "aam25d-build: warning: " << w << "\n";
  std::printf(
      "2D shape model: %d images, %d landmarks (%s), %d modes keep %.1f %% of the "
      "non-similarity variance; mean shape %.1f px wide\n",
      rep.images, model.landmark_count, model.landmark_scheme.c_str(), model.pdm2d.modeCount(),
      100 * model.shape_variance_kept,
      model.pdm2d.s0.head(model.landmark_count).maxCoeff() -
          model.pdm2d.s0.head(model.landmark_count).minCoeff());
  printAppearanceSummary(model, rep.texture.textures);
  printBoxRelations(model, rep.detections);
  saveModel(model, o.out_path);
  std::printf("wrote %s\n", o.out_path.c_str());
  if (!o.report_path.empty()) {
    const nlohmann::json report = {{"kind", "2d"},
                                   {"images", rep.images},
                                   {"shape_modes", model.pdm2d.modeCount()},
                                   {"shape_variance_kept", model.shape_variance_kept},
                                   {"appearance_modes", model.appearance.modeCount()},
                                   {"appearance_variance_kept", model.appearance.variance_kept},
                                   {"pixels", model.base_mesh.pixels.size()},
                                   {"shape3d_source", model.shape3d_source},
                                   {"shape3d_modes", model.shape3d.modeCount()},
                                   {"warnings", rep.warnings}};
    writeFileAtomically(o.report_path, [&](std::ostream& out) { out << report.dump(2) << "\n"; });
  }
  return 0;
}

// --photos: the photographs fitted by the source's PDM; with --photo-shapes their lifted shapes
// join the source's and the PDM is built again, which fits them once more. Left-out photographs
// are warned of and recorded in `report`.
std::vector<PhotographFit> addPhotographs(const Options& o, ShapeSource* src,
                                          PhotographReport* report) {
  std::vector<std::string> photos;
  std::string folders;
  for (const std::string& dir : o.photo_dirs) {
    const std::vector<std::string> listed = listImages(dir);
    photos.insert(photos.end(), listed.begin(), listed.end());
    folders += (folders.empty() ? "" : ", ") + dir;
  }
  PhotoFitOptions options;
  options.fit = o.fit;
  std::vector<PhotographFit> fits =
      fitPhotographs(src->build.model, photos, folders, options, report);
  if (o.photo_shapes) {
    for (const PhotographFit& f : fits) {
      src->shapes.push_back(liftedPhotographShape(src->build.model.pdm, f.fit, f.landmarks,
                                                  src->build.model.contour_curves));
      src->shape_persons.push_back(-1);  // no lab person: in every fold of the prior selection
    }
    const Camera camera = src->build.model.camera;
    const std::string scheme = src->build.model.landmark_scheme;
    src->build = buildShapeModel(src->shapes, camera, scheme, o.pca, o.contour_slide);
    std::printf("photograph shapes: %zu lifted at their fits' depths join the PDM's %zu others\n",
                fits.size(), src->shapes.size() - fits.size());
    fits = refitPhotographs(src->build.model, fits, options, report);
  }
  for (const std::string& w : report->left_out) std::cerr << "aam25d-build: warning: " << w << "\n";
  src->warnings.insert(src->warnings.end(), report->left_out.begin(), report->left_out.end());
  std::vector<double> rms, fov;
  for (const PhotographFit& f : fits) {
    rms.push_back(f.fit.fit.rms_px);
    const Camera& c = f.fit.camera;
    fov.push_back(2 * std::atan(0.5 * std::max(c.width, c.height) / c.K(0, 0)) * 180 / M_PI);
  }
  if (fits.empty()) throw Error(folders, "--photos: every photograph was left out");
  std::printf(
      "photographs: %zu of %d fitted (%zu left out), landmark RMS median %.2f px, field of view "
      "median %.1f degrees\n",
      fits.size(), report->listed, report->left_out.size(), median(rms), median(fov));
  return fits;
}

}  // namespace

namespace aam25d {

int runBuild(int argc, char** argv, const BuildExecution& execution) {
  Options o = parse(argc, argv);
  o.appearance.texture_blocks = execution.texture_blocks;
  if (!o.dirs_2d.empty()) return run2d(o);
  ShapeSource src = o.sessions.empty() ? fromMultiview(o) : fromStereo(o);
  PhotographReport photo_report;
  const std::vector<PhotographFit> photo_fits =
      o.photo_dirs.empty() ? std::vector<PhotographFit>{} : addPhotographs(o, &src, &photo_report);
  Model& model = src.build.model;
  if (!o.photo_dirs.empty() && o.photo_anchor_sd > 0) model.anchor_sd = o.photo_anchor_sd;

  // Monocular images: the PDM fitted to their landmarks gives their mesh (and ground truth):
  // the source's own images (multiview), each with its person, then --monocular's.
  std::vector<SourceImage> monocular = src.images;
  for (const std::string& dir : o.monocular_dirs)
    for (const std::string& image : listImages(dir)) monocular.push_back({image, -1});
  std::vector<std::string> paths;
  std::map<std::string, int> person_of;
  for (const SourceImage& image : monocular) {
    paths.push_back(image.path);
    person_of[image.path] = image.person;
  }
  std::vector<std::string> warnings;
  const std::vector<MonocularFit> fits = fitMonocularImages(model, paths, o.fit, &warnings);
  for (const std::string& w : warnings) std::cerr << "aam25d-build: warning: " << w << "\n";
  src.warnings.insert(src.warnings.end(), warnings.begin(), warnings.end());
  if (!fits.empty()) {
    std::vector<double> rms;
    for (const MonocularFit& f : fits) rms.push_back(f.fit.rms_px);
    std::printf("monocular fits: %zu images, landmark RMS median %.2f px, max %.2f px\n",
                fits.size(), median(rms), *std::max_element(rms.begin(), rms.end()));
    if (!o.shape_only) {
      std::vector<TextureSample> more = monocularTextureSamples(model, fits);
      for (TextureSample& s : more) s.group = person_of.at(s.image);
      src.samples.insert(src.samples.end(), more.begin(), more.end());
    }
  }

  if (!o.shape_only) {
    const std::vector<TextureSample> photos = photographTextureSamples(model, photo_fits);
    src.samples.insert(src.samples.end(), photos.begin(), photos.end());
  }

  AppearanceReport texture_report;
  if (!o.shape_only) texture_report = addAppearance(model, src.samples, o.appearance);
  PriorSelectionReport prior_report;
  if (!o.shape_only && o.prior_weight)
    model.prior_weight = *o.prior_weight;
  else if (!o.shape_only) {
    PriorSelectionOptions prior;
    prior.held_out_fits = execution.held_out_fits;
    prior_report = selectPriorWeight(model, src.shapes, src.shape_persons, src.samples, o.pca,
                                     o.appearance, prior);
  }
  TrainingFitReport fit_report;
  if (!o.shape_only) fit_report = addTrainingFitStatistics(model, src.samples);

  const double ipd = interPupillaryDistance(model);
  std::printf("shape model: %d landmarks (%s), %d modes keep %.1f %% of the variance\n",
              model.landmark_count, model.landmark_scheme.c_str(), model.pdm.modeCount(),
              100 * model.shape_variance_kept);
  if (std::isfinite(ipd)) std::printf("mean shape inter-pupillary distance: %.1f mm\n", ipd);
  std::printf("base pose t0 = (%.1f, %.1f, %.1f) mm; %zu triangles\n", model.base_pose.t.x(),
              model.base_pose.t.y(), model.base_pose.t.z(), model.triangles.size());
  if (!o.shape_only) {
    printAppearanceSummary(model, texture_report.textures);
    for (size_t i = 0; i < model.coarse_levels.size(); ++i)
      std::printf("  %s\n", coarseLevelSummary(model, i).c_str());
    if (prior_report.selected) {
      std::printf(
          "prior weight: %g, from %d held-out fits of %d persons in %d folds (weight: mean "
          "landmark RMS px, share within 7.5 px:",
          prior_report.weight, prior_report.fits, prior_report.persons,
          PriorSelectionOptions{}.folds);
      for (const PriorCandidate& c : prior_report.candidates)
        std::printf(" %g: %.2f, %.0f %%;", c.weight, c.mean_rms_px, 100 * c.within_7_5);
      std::printf(")\n");
    } else if (model.prior_weight) {
      std::printf("prior weight: %g (given)\n", *model.prior_weight);
    } else {
      std::printf("prior weight: not chosen (%s); the fitter's fallback applies\n",
                  prior_report.reason.c_str());
    }
    if (fit_report.fits > 0)
      std::printf(
          "robust scale: %d training fits (ESFA), error RMS median %.1f, Talwar threshold "
          "median %.1f grey levels\n",
          fit_report.fits, fit_report.median_rms, fit_report.median_sigma);
    printBoxRelations(model, fit_report.detections);
    if (texture_report.outside_samples > 0)
      std::printf("  %d textures reach beyond their image (border pixels repeated)\n",
                  texture_report.outside_samples);
  }
  const std::string implausible = implausibleFaceReason(model);
  if (!implausible.empty()) throw Error(o.out_path, "not written: " + implausible);
  saveModel(model, o.out_path);
  std::printf("wrote %s\n", o.out_path.c_str());

  if (!o.fits_path.empty())
    writeFileAtomically(o.fits_path,
                        [&](std::ostream& out) { out << fitsJson(fits).dump(1) << "\n"; });
  if (!o.report_path.empty()) {
    nlohmann::json report = src.report;
    report["inter_pupillary_mm"] = std::isfinite(ipd) ? nlohmann::json(ipd) : nlohmann::json();
    report["shape_modes"] = model.pdm.modeCount();
    report["shape_variance_kept"] = model.shape_variance_kept;
    report["appearance_modes"] = model.appearance.modeCount();
    report["appearance_variance_kept"] = model.appearance.variance_kept;
    report["pixels"] = model.base_mesh.pixels.size();
    report["monocular_fits"] = fits.size();
    report["photographs"] = {{"listed", photo_report.listed},
                             {"left_out", photo_report.left_out.size()}};
    report["prior_weight"] =
        model.prior_weight ? nlohmann::json(*model.prior_weight) : nlohmann::json();
    nlohmann::json tried = nlohmann::json::array();
    for (const PriorCandidate& c : prior_report.candidates)
      tried.push_back(
          {{"weight", c.weight}, {"mean_rms_px", c.mean_rms_px}, {"within_7_5", c.within_7_5}});
    report["prior_candidates"] = tried;
    report["warnings"] = src.warnings;
    writeFileAtomically(o.report_path, [&](std::ostream& out) { out << report.dump(2) << "\n"; });
  }
  return 0;
}

const char* buildUsage() { return kUsage; }

}  // namespace aam25d
