#pragma once
// Where the builder gets 2D landmarks for images that have no landmark file: a detector that
// finds the face and places the points: dlib's 68-point predictor, or a fitted AAM (the paper
// got the 2D shapes of its stereo pairs by fitting a 2D AAM).
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>

#include "common/landmarks.h"
#include "common/model.h"

namespace aam25d {

class LandmarkSource {
 public:
  virtual ~LandmarkSource() = default;
  virtual std::string name() const = 0;
  // Landmarks of the face in `image` (8-bit BGR, BGRA or grey, as cv::imread gives), or nullopt
  // when no face is found. Not thread-safe: one source per thread.
  virtual std::optional<Landmarks2D> detect(const cv::Mat& image) = 0;
};

inline constexpr char kDefaultDlibPredictorPath[] =
    "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

// dlib's HOG frontal face detector (its five components cover roughly +-40 deg of yaw) and the
// 68-point iBUG shape predictor. The largest face wins. The face is searched on a copy scaled to
// at most detect_max_side pixels (speed on large frames; images at or below that size are
// upsampled once to find small faces) and, when none is found there, once more at twice that
// scale; the points are placed on the full-resolution image. Scheme "ibug68".
class DlibLandmarkSource : public LandmarkSource {
 public:
  // Loads the predictor; a missing or unreadable file is an Error naming it.
  explicit DlibLandmarkSource(const std::string& predictor_path = kDefaultDlibPredictorPath,
                              int detect_max_side = 512);
  ~DlibLandmarkSource() override;
  DlibLandmarkSource(const DlibLandmarkSource&) = delete;
  DlibLandmarkSource& operator=(const DlibLandmarkSource&) = delete;

  std::string name() const override { return "dlib"; }
  std::optional<Landmarks2D> detect(const cv::Mat& image) override;

 private:
  struct Impl;  // keeps dlib's headers out of every includer
  std::unique_ptr<Impl> impl_;
};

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
