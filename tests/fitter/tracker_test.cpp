#include "fitter/tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "fit_fixture.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

// The first frame has no previous fit: the tracker detects, fits from the detection and
// reports the box; the next frame (the same image) starts from that fit without detecting.
TEST(Tracker, DetectsFirstThenTracksFromThePreviousFit) {
  const Model& model = test::fitFixtureModel();
  const Fitter fitter(model);
  const FaceDetector detector;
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

}  // namespace
}  // namespace aam25d
