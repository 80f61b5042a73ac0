#include "fitter/automatic_start.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "fit_fixture.h"
#if AAM25D_WITH_DLIB
#include "fitter/dlib_landmark_source.h"
#endif

namespace aam25d {
namespace {

// The anchors of a dlib start: the model's own deviation by default (an in-the-wild model holds
// one, aam25d-build --photos), none for a model without; an explicit deviation or 0 wins. The
// start keeps dlib's shape (the shape parameters are set).
TEST(AutomaticStarts, DlibStartsTakeTheModelsAnchorsUnlessToldOtherwise) {
#if !AAM25D_WITH_DLIB
  GTEST_SKIP() << "built without dlib";
#else
  if (!std::filesystem::exists(kDefaultDlibPredictorPath)) GTEST_SKIP() << "no dlib predictor";
  const std::vector<std::string> images = test::fitFixtureCamera1Images();
  ASSERT_FALSE(images.empty());
  const cv::Mat image = cv::imread(images[0]);
  Model model = test::fitFixtureModel();
  ASSERT_FALSE(model.anchor_sd.has_value());
  StartOptions dlib;
  dlib.init = InitKind::kDlib;
  const std::optional<InitialEstimate> plain = AutomaticStarts(model, dlib).dlibStart(model, image);
  ASSERT_TRUE(plain.has_value()) << "dlib found no face in " << images[0];
  EXPECT_TRUE(plain->anchors.empty());
  EXPECT_EQ(plain->p.size(), model.pdm.modeCount());  // the shape kept
  model.anchor_sd = 0.02;
  const std::optional<InitialEstimate> own = AutomaticStarts(model, dlib).dlibStart(model, image);
  ASSERT_TRUE(own.has_value());
  ASSERT_FALSE(own->anchors.empty());
  EXPECT_EQ(own->anchors.vertices.size(), 68u);
  // 0.02 of the outer eye corners' distance (iBUG 36 and 45, which are model vertices 36, 45).
  const double eyes = (own->anchors.points[36] - own->anchors.points[45]).norm();
  EXPECT_NEAR(own->anchors.sd_px, 0.02 * eyes, 1e-9);
  dlib.anchor_sd = 0;
  EXPECT_TRUE(AutomaticStarts(model, dlib).dlibStart(model, image)->anchors.empty());
  dlib.anchor_sd = 0.05;
  EXPECT_NEAR(AutomaticStarts(model, dlib).dlibStart(model, image)->anchors.sd_px, 0.05 * eyes,
              1e-9);
#endif
}

}  // namespace
}  // namespace aam25d
