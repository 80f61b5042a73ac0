// A downstream program that knows aam25d only through its installed headers and
// find_package(aam25d): loads a model file and an image, starts from a landmark file (iBUG .pts)
// or from the automatic start (dlib's points, the face detector's boxes and near misses: what
// aam25d-fit and the Python module start from), fits, and prints one result line
//   RESULT status=converged iterations=7 error=3.1 rms_px=0.42
// (rms_px against the truth landmarks when given). Exit 0 when the fit converged.
//
//   aam25d-consumer MODEL IMAGE START.pts|auto [TRUTH.pts] [--algorithm esfa]
#include <cstdio>
#include <exception>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/model_file.h"
#include "common/version.h"
#include "fitter/automatic_start.h"
#include "fitter/camera_rescale.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"
#include "fitter/multiview_fitter.h"
#include "fitter/rig_start.h"
#include "fitter/tracker.h"

namespace {

// The points between '{' and '}' of an iBUG .pts file, from its 1-based pixels to 0-based ones
// (pixel centres at integers, as the fitter's landmarks are).
std::vector<Eigen::Vector2d> readPts(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t open = text.find('{'), close = text.find('}');
  if (open == std::string::npos || close == std::string::npos || close < open)
    throw std::runtime_error(path + ": not a .pts file");
  std::istringstream points(text.substr(open + 1, close - open - 1));
  std::vector<Eigen::Vector2d> out;
  double x, y;
  while (points >> x >> y) out.emplace_back(x - 1.0, y - 1.0);
  return out;
}

int run(int argc, char** argv) {
  std::vector<std::string> args;
  aam25d::Params params;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--algorithm" && a + 1 < argc)
      params.algorithm = aam25d::algorithmFromName(argv[++a]);
    else
      args.push_back(arg);
  }
  if (args.size() < 3 || args.size() > 4) {
    std::fprintf(stderr,
                 "usage: aam25d-consumer MODEL IMAGE START.pts|auto [TRUTH.pts] "
                 "[--algorithm NAME]\n");
    return 2;
  }
  std::printf("aam25d %s\n", aam25d::kToolVersion);
  aam25d::Model model = aam25d::loadModel(args[0]);
  const cv::Mat image = cv::imread(args[1], cv::IMREAD_COLOR);
  if (image.empty()) throw std::runtime_error("cannot read image " + args[1]);
  // An image of another resolution from the same camera: rescale the model's camera.
  if (image.cols != model.camera.width || image.rows != model.camera.height)
    model = aam25d::withCameraSize(model, image.cols, image.rows);

  const aam25d::Fitter fitter(model, params);
  aam25d::InitialEstimate start;
  aam25d::FitResult r;
  if (args[2] == "auto") {
    const aam25d::AutomaticStarts starts(model);
    auto found = starts.fit(fitter, image);
    if (!found) {
      std::printf("RESULT status=no_face\n");
      return 1;
    }
    start = found->start;
    r = std::move(found->fit);
  } else {
    start = aam25d::initialEstimateFromLandmarks(model, readPts(args[2]));
    r = fitter.fit(image, start);
  }
  std::printf("RESULT status=%s iterations=%d error=%.3f", aam25d::fitStatusName(r.status).c_str(),
              r.iterations, r.error);
  if (args.size() == 4)
    std::printf(" rms_px=%.4f", aam25d::pointRms(r.landmarks, readPts(args[3])));
  std::printf(" yaw=%.2f pitch=%.2f roll=%.2f\n", r.head_pose.yaw, r.head_pose.pitch,
              r.head_pose.roll);
  // The multi-view API is installed too: the image as the one view of a rig is the same fit
  // (from the same start; an automatic start's fit went on from the best of several).
  if (args[2] == "auto") return r.status == aam25d::FitStatus::kConverged ? 0 : 1;
  const aam25d::MultiViewFitter rig(model, {aam25d::RigView{model.camera, {}}}, params);
  const aam25d::MultiViewFitResult as_rig = rig.fit({image}, start);
  const double rig_px = aam25d::pointRms(as_rig.fit.landmarks, r.landmarks);
  std::printf("RIG one_view_px=%.3g\n", rig_px);
  if (!(rig_px < 1e-3)) {
    std::printf("message: the one-view rig's fit differs from the fit\n");
    return 1;
  }
  if (!r.message.empty()) std::printf("message: %s\n", r.message.c_str());
  return r.status == aam25d::FitStatus::kConverged ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aam25d-consumer: %s\n", e.what());
    return 1;
  }
}
