// The outline band (aam25d-build --band, common/texture_frame.h): a model of the fixture's shape
// whose frames also hold the pixels just outside the landmarks' outline, on renders of its own
// instances (datasets/model_render.h draws the band too).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <random>

#include "builder/appearance_builder.h"
#include "common/texture_frame.h"
#include "common/warp.h"
#include "datasets/landmark_io.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

constexpr double kBand = 0.05;  // of the face's width, the value IMM measured best

// The fixture model's shape with the appearance rebuilt from its camera-1 images with a band
// (one level: the levels' own frames are laid out by the same code).
const Model& bandModel() {
  static std::once_flag once;
  static Model model;
  std::call_once(once, [] {
    model = test::fitFixtureModel();
    std::vector<TextureSample> samples;
    for (const std::string& image : test::fitFixtureCamera1Images()) {
      const fs::path pts = fs::path(image).replace_extension(".pts");
      samples.push_back({image, readLandmarks(pts.string(), model.landmark_count).points, 0, -1});
    }
    AppearanceOptions options;
    options.band = kBand;
    options.coarse_levels.clear();
    model.prior_weight.reset();
    addAppearance(model, samples, options);
  });
  return model;
}

// The frame holds the band: pixels outside every triangle, about 20 % more than the mesh alone
// at the same scale, and a render of an instance warped back by its true parameters is the
// instance's texture there as inside (the renderer's band strips and the warp's extended
// triangles agree, up to the render's noise, blur and the strips' corners). Measured: worst
// RMS 2.10 grey levels in the band, 1.97 inside (without the strips the band shows the
// background).
TEST(OutlineBand, RenderOfAnInstanceIsItsTextureInTheBand) {
  const Model& model = bandModel();
  ASSERT_GT(model.base_mesh.band, 2.0);
  const TextureFrame frame = textureFrameOf(model);
  const TextureFrame mesh_only =
      makeTextureFrame(frame.vertices, frame.triangles, frame.width, frame.height);
  std::vector<int> band_pixels, inner_pixels;
  for (int i = 0; i < frame.pixelCount(); ++i)
    (mesh_only.indexAt(frame.pixels[i].x(), frame.pixels[i].y()) < 0 ? band_pixels : inner_pixels)
        .push_back(i);
  EXPECT_GT(band_pixels.size(), 0.12 * inner_pixels.size());
  EXPECT_EQ(inner_pixels.size(), static_cast<size_t>(mesh_only.pixelCount()));

  std::mt19937 rng(3);
  double worst_band = 0, worst_inner = 0;
  for (int i = 0; i < 4; ++i) {
    const ModelInstance truth = test::randomInstance(model, rng);
    const cv::Mat image = test::renderForTest(model, truth, 40 + i);
    const Eigen::VectorXf warped =
        warpToFrame(toGreyFloat(image), frame, projectedMesh(model, truth.p, truth.pose));
    const AppearanceModel& a = model.appearance;
    const Eigen::VectorXd texture =
        a.mean + a.modes * truth.lambda.head(a.modeCount()) + a.gain_offset * truth.lambda.tail(2);
    auto rms = [&](const std::vector<int>& pixels) {
      double sum = 0;
      for (int k : pixels) sum += std::pow(warped[k] - texture[k], 2);
      return std::sqrt(sum / pixels.size());
    };
    worst_band = std::max(worst_band, rms(band_pixels));
    worst_inner = std::max(worst_inner, rms(inner_pixels));
  }
  std::printf("render vs texture, worst RMS over 4 renders: band %.2f, inside %.2f grey levels\n",
              worst_band, worst_inner);
  EXPECT_LT(worst_inner, 3.0);
  EXPECT_LT(worst_band, 3.5);
}

class OutlineBandFit : public ::testing::TestWithParam<Algorithm> {};

// The paper's perturbed starts (eqs. 48-49, k = 1) on renders of the band model's instances:
// the fit ends within 1 px of the truth, for an efficient, a simultaneous and a robust
// projected-out algorithm (the warp's extended weights run through all their Jacobians).
// Measured: ESFA 24, SFA 23, ERNFA 23 of 24.
TEST_P(OutlineBandFit, ConvergesFromPerturbedStarts) {
  const Model& model = bandModel();
  Params params;
  params.algorithm = GetParam();
  params.prior_weight = 0;
  params.coarse_to_fine = false;
  const Fitter fitter(model, params);
  std::mt19937 rng(23);
  const int images = test::quickMode() ? 2 : 8, per_image = 3;
  int trials = 0, converged = 0;
  for (int i = 0; i < images; ++i) {
    const ModelInstance truth = test::randomInstance(model, rng);
    const cv::Mat image = test::renderForTest(model, truth, 600 + i);
    const std::vector<Eigen::Vector2d> truth_2d = instanceLandmarks(model, truth);
    for (int j = 0; j < per_image; ++j) {
      const ModelInstance start = test::perturbed(model, truth, 1.0, rng);
      const FitResult r = fitter.fit(image, {start.pose, start.p, {}});
      ++trials;
      converged += pointRms(r.landmarks, truth_2d) <= 1.0;
    }
  }
  std::printf("band %s: %d/%d within 1 px\n", algorithmName(GetParam()).c_str(), converged, trials);
  EXPECT_GE(converged, trials * 80 / 100);
}

INSTANTIATE_TEST_SUITE_P(Algorithms, OutlineBandFit,
                         ::testing::Values(Algorithm::kEsfa, Algorithm::kSfa, Algorithm::kErnfa),
                         [](const ::testing::TestParamInfo<Algorithm>& info) {
                           return algorithmName(info.param);
                         });

}  // namespace
}  // namespace aam25d
