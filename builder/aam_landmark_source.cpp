#include <opencv2/core.hpp>

#include "builder/landmark_source.h"
#include "common/error.h"
#include "fitter/fitter.h"
#include "fitter/haar_face_detector.h"
#include "fitter/initial_estimate.h"

namespace aam25d {

AamLandmarkSource::AamLandmarkSource(Model model, const std::string& algorithm,
                                     int max_iterations) {
  Params params;
  if (!algorithm.empty())
    params.algorithm = algorithmFromName(algorithm);
  else
    params.algorithm = model.is2d() ? Algorithm::kSic2d : Algorithm::kEsfa;
  params.max_iterations = max_iterations;
  fitter_ = std::make_unique<Fitter>(std::move(model), params);
  detector_ = std::make_unique<HaarFaceDetector>();
}

AamLandmarkSource::~AamLandmarkSource() = default;

std::string AamLandmarkSource::name() const {
  return algorithmName(fitter_->params().algorithm) + " fit of the model";
}

std::optional<Landmarks2D> AamLandmarkSource::detect(const cv::Mat& image) {
  const Model& model = fitter_->model();
  const std::optional<InitialEstimate> start = detectInitialEstimate(model, *detector_, image);
  if (!start) return std::nullopt;
  const FitResult r = fitter_->fit(image, *start);
  if (r.status == FitStatus::kDiverged || r.status == FitStatus::kNoFace) return std::nullopt;
  Landmarks2D lm;
  lm.points = r.landmarks;
  lm.scheme = model.landmark_scheme;
  return lm;
}

}  // namespace aam25d
