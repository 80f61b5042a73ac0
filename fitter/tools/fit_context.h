#pragma once
// What one aam25d-fit run shares between its images and its videos: the options, the model, the
// prepared fitters per image size and the automatic starts.
#include <chrono>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "common/model.h"
#include "fitter/automatic_start.h"
#include "fitter/fitter_cache.h"
#include "fitter/tools/fit_options.h"
#include "fitter/tools/fit_output.h"

namespace aam25d {

using Clock = std::chrono::steady_clock;

struct FitContext {
  Options options;
  const Model* model = nullptr;
  std::unique_ptr<FitterCache> fitters;
  std::unique_ptr<AutomaticStarts> starts;  // not for --init landmarks on images alone
};

// The fitter for an image or a video of this size; the first of a new size warns when its
// camera is rescaled (or is refused: another aspect ratio).
// stated_focal_px: the focal length the input's file states (a photograph's EXIF data).
FitterCache::Prepared preparedFitter(FitContext& ctx, cv::Size size, const std::string& input,
                                     std::optional<double> stated_focal_px = std::nullopt);

// The camera a record's fit went through.
void setCamera(const FitterCache::Prepared& prepared, FitRecord* r);

double millisecondsSince(Clock::time_point t0);

}  // namespace aam25d
