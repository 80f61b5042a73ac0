#include "fitter/tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "common/pdm.h"
#include "datasets/landmark_io.h"
#include "fit_fixture.h"
#include "fitter/haar_face_detector.h"
#include "fitter/internal/parameter_prior.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

// The fits a tracker's frames must equal: the model's weight coarse to fine (seeds and
// detections), the finest level without the prior (tracked frames) and with it (their refits).
struct TrackedFits {
  explicit TrackedFits(const Model& model)
      : fitter(model),
        ml(model, with(fitter.params(), 0.0)),
        finest(model, with(fitter.params(), {})) {}
  // A tracked frame's parameters: its prior weight, its levels, the landmark tolerance.
  static Params with(Params p, std::optional<double> prior, bool coarse_to_fine = false) {
    if (prior) p.prior_weight = *prior;
    p.coarse_to_fine = coarse_to_fine;
    p.landmark_tolerance_px = TrackerParams{}.tracked_landmark_tolerance_px;
    return p;
  }
  Fitter fitter, ml, finest;
};

// The first frame has no previous fit: the tracker detects, fits from the detection and
// reports the box; the next frame (the same image) starts from that fit without detecting.
TEST(Tracker, DetectsFirstThenTracksFromThePreviousFit) {
  const Model& model = test::fitFixtureModel();
  const Fitter fitter(model);
  const HaarFaceDetector detector;
  for (const std::string& path : test::fitFixtureCamera1Images()) {
    const cv::Mat image = cv::imread(path);
    const std::vector<cv::Rect> faces = detector.detect(image);
    if (faces.empty()) continue;
    Tracker tracker(fitter, detector);
    const TrackedFrame first = tracker.track(image);
    EXPECT_TRUE(first.redetected);
    ASSERT_TRUE(first.detection.has_value());
    EXPECT_EQ(*first.detection, faces[0]);
    if (first.lost) continue;  // a poor detection start; try the next image
    const TrackedFrame second = tracker.track(image);
    EXPECT_FALSE(second.redetected);
    EXPECT_FALSE(second.detection.has_value());
    EXPECT_LT(pointRms(second.fit.landmarks, first.fit.landmarks), 1.0);
    return;
  }
  FAIL() << "no fixture capture was detected and fitted";
}

// A seed and a detection are fitted with the fitter's own prior and levels; the frames that
// start from the previous fit with TrackerParams::tracked_prior_weight (default 0), the finest
// level alone (TrackerParams::tracked_coarse_to_fine, default false) and the landmark tolerance
// (TrackerParams::tracked_landmark_tolerance_px): the same as such a fit from the previous
// result.
TEST(Tracker, TrackedFramesUseTheTrackingPriorWeightAndTheFinestLevel) {
  const Model& model = test::fitFixtureModel();
  ASSERT_FALSE(model.coarse_levels.empty());
  const TrackedFits fits(model);
  const Fitter& fitter = fits.fitter;
  const Fitter& ml_fitter = fits.ml;
  const Fitter& finest_fitter = fits.finest;
  ASSERT_GT(priorWeight(model, fitter.params()), 0);
  const HaarFaceDetector detector;
  const cv::Mat image = cv::imread(test::fitFixtureCamera1Images().at(0));
  const InitialEstimate seed = initialEstimateFromLandmarks(
      model, projectPoints(model.camera, model.base_pose, shapeInstance(model.pdm, {})));
  Tracker tracker(fitter, detector);
  tracker.seed(seed);
  const TrackedFrame first = tracker.track(image);
  // The seed: the model's prior, every level.
  EXPECT_EQ(first.fit.landmarks, fitter.fit(image, seed).landmarks);
  EXPECT_EQ(first.fit.level_iterations.size(), model.coarse_levels.size() + 1);
  ASSERT_FALSE(first.lost);
  const TrackedFrame second = tracker.track(image);
  ASSERT_FALSE(second.redetected);
  const InitialEstimate from_first{first.fit.head_pose.pdm_to_camera, first.fit.p,
                                   first.fit.lambda};
  EXPECT_EQ(second.fit.landmarks, ml_fitter.fit(image, from_first).landmarks);
  EXPECT_EQ(second.fit.level_iterations.size(), 1u);
  TrackerParams same;
  same.tracked_prior_weight.reset();  // unset: the fitter's weight for every frame
  Tracker plain(fitter, detector, same);
  plain.seed(seed);
  plain.track(image);
  EXPECT_EQ(plain.track(image).fit.landmarks, finest_fitter.fit(image, from_first).landmarks);
  same.tracked_coarse_to_fine = true;  // every level for every frame
  Tracker levels(fitter, detector, same);
  levels.seed(seed);
  levels.track(image);
  const Fitter every_level(model, TrackedFits::with(fitter.params(), {}, true));
  EXPECT_EQ(levels.track(image).fit.landmarks, every_level.fit(image, from_first).landmarks);
}

// The implausibility bound is the chi-square quantile of a normal tail: against tabulated
// 0.999 quantiles (z = 3.0902): within 1.5 % at 5 modes, 0.5 % from 15 (Wilson-Hilferty's
// approximation is better the more degrees of freedom).
TEST(Tracker, ImplausibleShapeDistanceIsTheChiSquareQuantile) {
  EXPECT_NEAR(implausibleShapeDistance(5, 3.0902), 20.515, 0.015 * 20.515);
  EXPECT_NEAR(implausibleShapeDistance(15, 3.0902), 37.697, 0.005 * 37.697);
  EXPECT_NEAR(implausibleShapeDistance(40, 3.0902), 73.402, 0.005 * 73.402);
  EXPECT_GT(implausibleShapeDistance(15, 8), implausibleShapeDistance(15, 5));
  EXPECT_TRUE(std::isinf(implausibleShapeDistance(15, INFINITY)));
  const Model& model = test::fitFixtureModel();
  Eigen::VectorXd p = Eigen::VectorXd::Zero(model.pdm.modeCount());
  p(0) = 3 * std::sqrt(model.pdm.variances(0));
  EXPECT_NEAR(shapeDistanceSquared(model, p), 9.0, 1e-9);
}

// A tracked frame whose shape ends beyond the bound is fitted again from the same start with
// the fitter's prior weight (the finest level, as tracked frames are); with the test off it
// keeps its maximum-likelihood fit.
TEST(Tracker, ImplausibleTrackedShapesAreFittedAgainWithThePrior) {
  const Model& model = test::fitFixtureModel();
  const TrackedFits fits(model);
  const Fitter& fitter = fits.fitter;
  const Fitter& ml_fitter = fits.ml;
  const Fitter& finest_fitter = fits.finest;
  ASSERT_GT(priorWeight(model, fitter.params()), 0);
  const HaarFaceDetector detector;
  const cv::Mat image = cv::imread(test::fitFixtureCamera1Images().at(0));
  const InitialEstimate seed = initialEstimateFromLandmarks(
      model, projectPoints(model.camera, model.base_pose, shapeInstance(model.pdm, {})));
  TrackerParams strict;
  strict.implausible_shape_sigmas = -10;  // a bound of 0: every shape but the mean is beyond it
  Tracker tracker(fitter, detector, strict);
  tracker.seed(seed);
  const TrackedFrame first = tracker.track(image);
  ASSERT_FALSE(first.lost);
  EXPECT_FALSE(first.refitted);  // a seed is fitted with the prior already
  const InitialEstimate from_first{first.fit.head_pose.pdm_to_camera, first.fit.p,
                                   first.fit.lambda};
  const FitResult ml_fit = ml_fitter.fit(image, from_first);
  ASSERT_EQ(implausibleShapeDistance(model.pdm.modeCount(), -10), 0);
  ASSERT_GT(shapeDistanceSquared(model, ml_fit.p), 0);
  const TrackedFrame second = tracker.track(image);
  EXPECT_TRUE(second.refitted);
  EXPECT_EQ(second.fit.landmarks, finest_fitter.fit(image, from_first).landmarks);
  TrackerParams off;
  off.implausible_shape_sigmas = INFINITY;
  Tracker plain(fitter, detector, off);
  plain.seed(seed);
  plain.track(image);
  const TrackedFrame kept = plain.track(image);
  EXPECT_FALSE(kept.refitted);
  EXPECT_EQ(kept.fit.landmarks, ml_fit.landmarks);
}

// A feature model's fits are not in grey levels: its error test is in sigmas of its own
// residual. Seeded at the true landmarks of a training capture, the IGO tracker keeps the face
// from frame to frame at the default threshold, and re-detects every frame at a threshold no
// fit can meet; the grey threshold (30 grey levels) does not apply to it.
TEST(Tracker, FeatureModelsTestTheirErrorInTheirOwnUnits) {
  const Model& model = test::featureFixtureModel(FeatureType::kIgo);
  const double sigma = std::sqrt(residualVariance(model));
  ASSERT_GT(sigma, 0);
  ASSERT_LT(sigma, 1);  // orientations: far below a grey level
  const Fitter fitter(model);
  const HaarFaceDetector detector;
  const std::string path = test::fitFixtureCamera1Images().at(0);
  const cv::Mat image = cv::imread(path);
  const InitialEstimate seed = initialEstimateFromLandmarks(
      model, readLandmarks(fs::path(path).replace_extension(".pts").string()).points);
  Tracker tracker(fitter, detector);
  tracker.seed(seed);
  const TrackedFrame first = tracker.track(image);
  ASSERT_FALSE(first.lost);
  EXPECT_LT(first.fit.error, TrackerParams{}.feature_max_error_sigmas * sigma);
  EXPECT_FALSE(tracker.track(image).redetected);
  TrackerParams strict;
  strict.max_error = 0;  // a grey model's threshold: ignored here
  Tracker same(fitter, detector, strict);
  same.seed(seed);
  same.track(image);
  EXPECT_FALSE(same.track(image).redetected);
  strict.feature_max_error_sigmas = 1e-6;
  Tracker never(fitter, detector, strict);
  never.seed(seed);
  never.track(image);
  EXPECT_TRUE(never.track(image).redetected);
}

}  // namespace
}  // namespace aam25d
