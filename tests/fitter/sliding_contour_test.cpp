// The contour landmarks that slide with the pose (common/contour_slide.h), fitted: renders of the
// fixture model's own instances turned 0-60 degrees, whose outline the renderer draws at the
// silhouette of the curves, so that the true 2D contour is known. The robust fit (it culls the
// far cheek's hidden triangles, which the non-robust fits sample as the nose that hides them)
// lands the contour points on it; the same fit with the contour fixed cannot; a frontal face
// fits with the defaults as without the slide.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "common/contour_slide.h"
#include "datasets/model_render.h"
#include "fit_fixture.h"
#include "fitter/fit_description.h"
#include "fitter/fitter.h"

namespace aam25d {
namespace {

struct ContourError {
  double rms = 0, worst = 0;
};

ContourError contourError(const Model& model, const std::vector<Eigen::Vector2d>& a,
                          const std::vector<Eigen::Vector2d>& b) {
  ContourError e;
  for (const ContourCurve& c : model.contour_curves) {
    const double d = (a[c.vertex] - b[c.vertex]).norm();
    e.rms += d * d;
    e.worst = std::max(e.worst, d);
  }
  e.rms = std::sqrt(e.rms / model.contour_curves.size());
  return e;
}

Model withoutCurves(Model model) {
  model.contour_curves.clear();
  return model;
}

// The fixture with the curves aam25d-build gives an iBUG-68 model by default.
const Model& slidingFixture() {
  static const Model model = [] {
    Model m = test::fitFixtureModel();
    m.contour_curves = contourCurvesOf(m);
    return m;
  }();
  return model;
}

TEST(SlidingContour, TurnedRendersFitTheirSilhouette) {
  const Model& model = slidingFixture();
  ASSERT_GE(model.contour_curves.size(), 10u) << "the fixture's iBUG jaw has curves";
  Params params;
  params.algorithm = Algorithm::kErsfa;
  const Fitter sliding(model, params), fixed(withoutCurves(model), params);
  std::mt19937 rng(31);
  for (const double yaw : {20.0, 40.0, 60.0}) {
    const ModelInstance truth = test::randomInstance(model, rng, 0.5, 0.5, yaw);
    const cv::Mat image = test::renderForTest(model, truth, 700 + static_cast<unsigned>(yaw));
    const std::vector<Eigen::Vector2d> truth_2d = instanceLandmarks(model, truth);
    const ModelInstance start = test::perturbed(model, truth, 0.5, rng);
    const InitialEstimate from{start.pose, start.p, start.lambda};
    const ContourError slid = contourError(model, sliding.fit(image, from).landmarks, truth_2d);
    const ContourError still = contourError(model, fixed.fit(image, from).landmarks, truth_2d);
    std::printf("yaw %2.0f: contour RMS %.2f px (worst %.2f) sliding, %.2f px (worst %.2f) fixed\n",
                yaw, slid.rms, slid.worst, still.rms, still.worst);
    EXPECT_LT(slid.rms, 1.0) << "yaw " << yaw;
    EXPECT_LT(slid.worst, 2.0) << "yaw " << yaw;
    EXPECT_GT(still.rms, 2.0) << "yaw " << yaw;
  }
}

TEST(SlidingContour, AFrontalFaceFitsAsWithoutTheSlide) {
  const Model& model = slidingFixture();
  const Fitter sliding(model), fixed(withoutCurves(model));
  std::mt19937 rng(32);
  for (int trial = 0; trial < 2; ++trial) {
    const ModelInstance truth = test::randomInstance(model, rng);
    const cv::Mat image = test::renderForTest(model, truth, 800 + trial);
    const ModelInstance start = test::perturbed(model, truth, 0.5, rng);
    const InitialEstimate from{start.pose, start.p, start.lambda};
    const FitResult a = sliding.fit(image, from), b = fixed.fit(image, from);
    EXPECT_LT(pointRms(a.landmarks, instanceLandmarks(model, truth)), 1.0);
    for (size_t k = 0; k < a.landmarks.size(); ++k)
      EXPECT_LT((a.landmarks[k] - b.landmarks[k]).norm(), 0.05) << "vertex " << k;
  }
}

}  // namespace
}  // namespace aam25d
