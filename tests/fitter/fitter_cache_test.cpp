#include "fitter/fitter_cache.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "common/error.h"
#include "fit_fixture.h"
#include "test_data.h"

namespace aam25d {
namespace {

// A folder of photographs, each of another size, fitted with --focal: the cache never holds
// more than its capacity of prepared fitters (the 24 GB a folder of 723 such photographs once
// reached came from keeping all of them), and a fitter a caller still holds outlives its entry.
TEST(FitterCache, ImagesOfAThousandSizesHoldAtMostTheCapacity) {
  const Model& model = test::fitFixtureModel();
  CameraChoice focal;
  focal.kind = CameraChoice::Kind::kFocal;
  focal.focal_px = 1000;
  Params params;
  params.max_iterations = 5;
  FitterCache cache(model, params, "fixture.aam25d", focal, 4);
  EXPECT_EQ(cache.size(), 1u);  // the camera's own size, prepared up front
  // Quick mode (the sanitizer run): 100 sizes; the bound is the same.
  const int sizes = test::quickMode() ? 100 : 1000;
  std::vector<std::weak_ptr<const Fitter>> made;
  std::shared_ptr<const Fitter> held;
  for (int i = 0; i < sizes; ++i) {
    const int width = 200 + i, height = 150 + (i * 7) % 400;
    const FitterCache::Prepared p = cache.get(width, height, "photo.jpg");
    ASSERT_TRUE(p.made);
    EXPECT_EQ(p.fitter->model().camera.width, width);
    EXPECT_EQ(p.fitter->model().camera.height, height);
    EXPECT_EQ(p.camera_origin.source, "focal");
    if (i == 0) held = p.fitter;
    made.push_back(p.fitter);
    ASSERT_LE(cache.size(), cache.capacity());
  }
  size_t alive = 0;
  for (const std::weak_ptr<const Fitter>& f : made) alive += !f.expired();
  EXPECT_EQ(alive, cache.capacity() + 1) << "the cache's fitters and the one held here";
  EXPECT_EQ(held->model().camera.width, 200);  // evicted long ago, still valid
}

TEST(FitterCache, TheMostRecentlyUsedSizesStayPrepared) {
  const Model& model = test::fitFixtureModel();
  FitterCache cache(model, Params{}, "fixture.aam25d", {}, 2);
  const int w = model.camera.width, h = model.camera.height;
  const FitterCache::Prepared own = cache.get(w, h, "a.png");
  EXPECT_FALSE(own.made);  // prepared by the constructor
  EXPECT_EQ(own.camera_origin.source, "model");
  EXPECT_FALSE(own.camera_origin.rescaled);
  EXPECT_TRUE(own.warning.empty());
  const FitterCache::Prepared half = cache.get(w / 2, h / 2, "half.png");
  EXPECT_TRUE(half.made);
  EXPECT_TRUE(half.camera_origin.rescaled);
  EXPECT_EQ(half.camera_origin.source, "model, rescaled");
  EXPECT_NE(half.warning.find("'half.png' is"), std::string::npos) << half.warning;
  // Used again: the same fitter, no warning the second time.
  const FitterCache::Prepared again = cache.get(w / 2, h / 2, "half2.png");
  EXPECT_FALSE(again.made);
  EXPECT_TRUE(again.warning.empty());
  EXPECT_EQ(again.fitter.get(), half.fitter.get());
  // A third size evicts the least recently used (the half size was used last but one, the own
  // size before it): the own size is prepared anew, the half size is kept.
  cache.get(w / 4, h / 4, "quarter.png");
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_FALSE(cache.get(w / 4, h / 4, "q.png").made);
  EXPECT_FALSE(cache.get(w / 2, h / 2, "h.png").made);
  EXPECT_TRUE(cache.get(w, h, "a.png").made);
  EXPECT_EQ(cache.get(w, h, "a.png").camera_origin.source, "model");
}

// A photograph of an unknown camera under the model's camera is never refused: the focal length
// its file states, else the model's camera rescaled (same aspect ratio), else the default field
// of view. Each camera is its own cache entry, the stated focal's too.
TEST(FitterCache, PhotographsOfUnknownCamerasGetTheStatedOrTheDefaultCamera) {
  const Model& model = test::fitFixtureModel();
  FitterCache cache(model, Params{}, "fixture.aam25d", {}, 4);
  const int w = model.camera.width, h = model.camera.height;
  const FitterCache::Prepared square = cache.get(300, 300, "square.jpg");
  EXPECT_EQ(square.camera_origin.source, "field of view");
  EXPECT_NE(square.warning.find("square.jpg"), std::string::npos) << square.warning;
  EXPECT_NE(square.warning.find("60 degree field of view"), std::string::npos) << square.warning;
  const Eigen::Matrix3d K = square.fitter->model().camera.K;
  EXPECT_NEAR(K(0, 0), 150 / std::tan(M_PI / 6), 1e-9);  // 60 degrees across 300 px
  EXPECT_NEAR(K(0, 2), 149.5, 1e-12);
  EXPECT_NEAR(K(1, 2), 149.5, 1e-12);
  const FitterCache::Prepared stated = cache.get(300, 300, "exif.jpg", 420.0);
  EXPECT_TRUE(stated.made);
  EXPECT_EQ(stated.camera_origin.source, "exif");
  EXPECT_EQ(stated.fitter->model().camera.K(0, 0), 420.0);
  EXPECT_NE(stated.warning.find("420 px"), std::string::npos) << stated.warning;
  EXPECT_FALSE(cache.get(300, 300, "again.jpg", 420.0).made);
  EXPECT_FALSE(cache.get(300, 300, "again.jpg").made);
  // The model's own size keeps the model's camera whatever the file says: it is calibrated.
  EXPECT_EQ(cache.get(w, h, "own.png", 420.0).camera_origin.source, "model");
  EXPECT_EQ(cache.get(w / 2, h / 2, "half.png").camera_origin.source, "model, rescaled");
  EXPECT_EQ(cache.get(w / 2, h / 2, "half.png", 420.0).camera_origin.source, "exif");
  EXPECT_EQ(defaultFocalPx(200, 400), defaultFocalPx(400, 100));  // the longer side
}

// A calibration file of another aspect ratio is not the photograph's camera: an Error naming
// the image and the file.
TEST(FitterCache, ACameraFileOfAnotherAspectRatioIsRefused) {
  const Model& model = test::fitFixtureModel();
  CameraChoice file;
  file.kind = CameraChoice::Kind::kFile;
  file.file_camera = model.camera;
  file.file = "camera.yml";
  FitterCache cache(model, Params{}, "fixture.aam25d", file, 2);
  try {
    cache.get(model.camera.width, model.camera.width, "square.png", 420.0);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("square.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("camera.yml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("another aspect ratio"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aam25d
