#pragma once
// The builder's second landmark source beside dlib's (fitter/dlib_landmark_source.h): a fitted AAM
// (the paper got the 2D shapes of its stereo pairs by fitting a 2D AAM).
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>

#include "common/landmark_source.h"
#include "common/landmarks.h"
#include "common/model.h"

namespace aam25d {

class Fitter;
class FaceDetector;

// A model of this project fitted from the Viola-Jones start: a 2D AAM (aam25d-build --2d) with
// SIC, or a 2.5D model with ESFA, unless `algorithm` names another. The model's scheme. A fit
// that diverges counts as no face. Any image size for a 2D model; a 2.5D model needs images of
// its camera's size (an Error naming the size otherwise).
class AamLandmarkSource : public LandmarkSource {
 public:
  // Throws Error when the model cannot be fitted or the algorithm does not fit its kind.
  explicit AamLandmarkSource(Model model, const std::string& algorithm = "",
                             int max_iterations = 60);
  ~AamLandmarkSource() override;
  AamLandmarkSource(const AamLandmarkSource&) = delete;
  AamLandmarkSource& operator=(const AamLandmarkSource&) = delete;

  std::string name() const override;
  std::optional<Landmarks2D> detect(const cv::Mat& image) override;

 private:
  std::unique_ptr<Fitter> fitter_;
  std::unique_ptr<FaceDetector> detector_;
};

}  // namespace aam25d
