#include "fitter/fitter_cache.h"

#include <gtest/gtest.h>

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
  // Another aspect ratio needs a calibration: an Error naming the image.
  try {
    cache.get(w, w, "square.png");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("square.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("another aspect ratio"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aam25d
