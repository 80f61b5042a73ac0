#include "fitter/tools/fit_context.h"

#include <cstdio>

namespace aam25d {

// The fitter for an image or a video of this size; the first of a new camera warns when it is
// assumed (rescaled, the file's stated focal length, the default field of view) or is refused
// (a --camera file of another aspect ratio).
FitterCache::Prepared preparedFitter(FitContext& ctx, cv::Size size, const std::string& input,
                                     std::optional<double> stated_focal_px) {
  FitterCache::Prepared prepared =
      ctx.fitters->get(size.width, size.height, input, stated_focal_px);
  if (!prepared.warning.empty())
    std::fprintf(stderr, "aam25d-fit: warning: %s\n", prepared.warning.c_str());
  return prepared;
}

// The camera a record's fit went through.
void setCamera(const FitterCache::Prepared& prepared, FitRecord* r) {
  r->camera_source = prepared.camera_origin.source;
  r->camera_rescaled = prepared.camera_origin.rescaled;
  r->camera = prepared.fitter->model().camera;
}

double millisecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace aam25d
