// withCameraSize: the model camera rescaled to another image size of the same aspect ratio.
#include "fitter/camera_rescale.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>

#include "common/error.h"
#include "common/model_levels.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"
#include "datasets/experiment_measures.h"

namespace aam25d {
namespace {

// A pixel of the original size in the rescaled image (pixel centres kept).
Eigen::Vector2d rescaled(const Eigen::Vector2d& x, double sx, double sy) {
  return {(x.x() + 0.5) * sx - 0.5, (x.y() + 0.5) * sy - 0.5};
}

TEST(CameraRescale, ProjectionsFollowTheImage) {
  Model model = test::fitFixtureModel();
  model.camera.D = Eigen::VectorXd(5);
  model.camera.D << -0.2, 0.05, 0.001, -0.002, 0.01;  // distortion must not matter
  model.camera.K(0, 1) = 0.3;                         // nor skew
  const int w = model.camera.width / 2, h = model.camera.height / 2;
  const Model half = withCameraSize(model, w, h);
  EXPECT_EQ(half.camera.width, w);
  EXPECT_EQ(half.camera.height, h);
  const double sx = static_cast<double>(w) / model.camera.width;
  const double sy = static_cast<double>(h) / model.camera.height;
  double worst = 0;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-150, 150);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d X(u(rng), u(rng), 600 + u(rng));
    const Eigen::Vector2d a = rescaled(projectPoint(model.camera, X), sx, sy);
    worst = std::max(worst, (a - projectPoint(half.camera, X)).norm());
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR(half.base_mesh.scale, model.base_mesh.scale / std::sqrt(sx * sy),
              1e-12 * model.base_mesh.scale);
  // frame = scale * camera_pixel + offset describes the same frame point in both.
  const Eigen::Vector2d pixel(412.3, 297.8);
  const Eigen::Vector2d a = model.base_mesh.scale * pixel + model.base_mesh.offset;
  const Eigen::Vector2d b = half.base_mesh.scale * rescaled(pixel, sx, sy) + half.base_mesh.offset;
  EXPECT_LT((a - b).norm(), 1e-9);
  // So do the coarse-to-fine levels' frames, and their smoothing shrinks with the image.
  ASSERT_FALSE(model.coarse_levels.empty()) << "the fixture model has no coarse levels";
  ASSERT_EQ(half.coarse_levels.size(), model.coarse_levels.size());
  for (size_t i = 0; i < model.coarse_levels.size(); ++i) {
    const BaseMeshGeometry& g = model.coarse_levels[i].base_mesh;
    const BaseMeshGeometry& gh = half.coarse_levels[i].base_mesh;
    EXPECT_NEAR(gh.scale, g.scale / std::sqrt(sx * sy), 1e-12 * g.scale) << "level " << i + 1;
    EXPECT_LT((g.scale * pixel + g.offset - gh.scale * rescaled(pixel, sx, sy) - gh.offset).norm(),
              1e-9)
        << "level " << i + 1;
    // A level's stored smoothing is levelImageBlur of its frame scale; the rescaled one is
    // that of the rescaled frame scale.
    EXPECT_NEAR(model.coarse_levels[i].image_blur, levelImageBlur(g.scale), 1e-9);
    EXPECT_NEAR(half.coarse_levels[i].image_blur, levelImageBlur(gh.scale), 1e-9)
        << "level " << i + 1;
    EXPECT_LT(half.coarse_levels[i].image_blur, model.coarse_levels[i].image_blur);
  }
  // Everything metric is untouched.
  EXPECT_EQ(half.camera.D, model.camera.D);
  EXPECT_EQ(half.base_pose.t, model.base_pose.t);
  EXPECT_EQ(half.pdm.s0, model.pdm.s0);
  // The same size is the same model.
  const Model same = withCameraSize(model, model.camera.width, model.camera.height);
  EXPECT_EQ(same.camera.K, model.camera.K);
  EXPECT_EQ(same.base_mesh.scale, model.base_mesh.scale);
}

TEST(CameraRescale, HalfSizeFitAgreesWithTheFullSizeFit) {
  const Model& model = test::fitFixtureModel();
  std::mt19937 rng(17);
  const ModelInstance truth = test::randomInstance(model, rng, 0.5, 0.5, 6.0);
  const cv::Mat full = test::renderForTest(model, truth, 7);
  cv::Mat half;
  const int w = model.camera.width / 2, h = model.camera.height / 2;
  cv::resize(full, half, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  // The same metric start for both: the perturbed truth's shape and pose.
  const ModelInstance start = test::perturbed(model, truth, 0.5, rng);
  const InitialEstimate init{start.pose, start.p, start.lambda};
  const FitResult rf = Fitter(model).fit(full, init);
  const FitResult rh = Fitter(withCameraSize(model, w, h)).fit(half, init);
  EXPECT_EQ(rf.status, FitStatus::kConverged);
  EXPECT_EQ(rh.status, FitStatus::kConverged) << rh.message;
  std::vector<Eigen::Vector2d> full_in_half;
  for (const Eigen::Vector2d& x : rf.landmarks) full_in_half.push_back(rescaled(x, 0.5, 0.5));
  std::vector<Eigen::Vector2d> truth_in_half;
  for (const Eigen::Vector2d& x : instanceLandmarks(model, truth))
    truth_in_half.push_back(rescaled(x, 0.5, 0.5));
  const double agree = pointRms(rh.landmarks, full_in_half);
  std::printf(
      "full: %d iterations, %.3f px from the truth; half: %d iterations, %.3f half-size px from "
      "the truth; full vs half %.3f half-size px; 3D shapes %.2f mm apart\n",
      rf.iterations, pointRms(rf.landmarks, instanceLandmarks(model, truth)), rh.iterations,
      pointRms(rh.landmarks, truth_in_half), agree, shapeRms3d(rf.shape_camera, rh.shape_camera));
  EXPECT_LT(agree, 1.0);
  EXPECT_LT(pointRms(rh.landmarks, truth_in_half), 1.0);
}

TEST(CameraRescale, RefusesAnotherAspectRatio) {
  const Model& model = test::fitFixtureModel();
  const int W = model.camera.width, H = model.camera.height;
  try {
    withCameraSize(model, W, H / 2);
    FAIL() << "accepted another aspect ratio";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(std::to_string(W) + "x" + std::to_string(H / 2)), std::string::npos) << m;
    EXPECT_NE(m.find(std::to_string(W) + "x" + std::to_string(H)), std::string::npos) << m;
  }
  EXPECT_THROW(withCameraSize(model, 0, H), Error);
  // Within 1 %: accepted (e.g. a 1 px crop of a half-size image).
  EXPECT_TRUE(sameAspectRatio(model.camera, W / 2, H / 2 - 1));
  EXPECT_NO_THROW(withCameraSize(model, W / 2, H / 2 - 1));
  EXPECT_FALSE(sameAspectRatio(model.camera, W, static_cast<int>(H * 1.02)));
}

}  // namespace
}  // namespace aam25d
