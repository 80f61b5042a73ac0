// The fit's instance turns the deformation with the head (common/warp_jacobian.h posedInstance).
// The fixture's own stereo captures show its training faces turned by up to about 33 degrees,
// rendered from a mesh with exact landmarks; fitted with the defaults from their landmark files,
// they must land on those landmarks. With eq. 1's unturned deformation 3 of the 20 ended beyond
// 2 px (median 1.07 px); turned, all 20 are within 2 px (median 0.41 px).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "datasets/synthetic_captures.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

TEST(TurnedFaces, TheModelsOwnTurnedFacesFitToTheirExactLandmarks) {
  const fs::path captures = fs::path(test::fitFixtureModelPath()).parent_path() / "cap";
  const SyntheticCaptureTruth truth = readSyntheticCaptureTruth((captures / "truth.json").string());
  const Model& model = test::fitFixtureModel();
  const Fitter fitter(model);
  std::vector<double> rms;
  for (const SyntheticFace& face : truth.faces) {
    const std::string path = (captures / "faces/cam1" / (face.name + ".png")).string();
    const cv::Mat image = cv::imread(path);
    ASSERT_FALSE(image.empty()) << path;
    const FitResult r =
        fitter.fit(image, initialEstimateFromLandmarks(model, face.noisy[0].points));
    ASSERT_NE(r.status, FitStatus::kDiverged) << path << ": " << r.message;
    rms.push_back(pointRms(r.landmarks, face.landmarks2d[0]));
  }
  ASSERT_GE(rms.size(), 10u);
  const long within = std::count_if(rms.begin(), rms.end(), [](double e) { return e <= 2.0; });
  std::sort(rms.begin(), rms.end());
  const double median = rms[rms.size() / 2];
  std::printf("turned faces: %ld of %zu within 2 px, median %.2f px, worst %.2f px\n", within,
              rms.size(), median, rms.back());
  EXPECT_GE(within, static_cast<long>(rms.size()) - 1);
  EXPECT_LT(median, 0.7);
}

}  // namespace
}  // namespace aam25d
