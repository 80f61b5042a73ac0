// withCamera: a model built through camera A fits images taken by another camera B.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "common/error.h"
#include "common/pdm.h"
#include "fit_fixture.h"
#include "fitter/camera_rescale.h"
#include "fitter/fitter.h"
#include "fitter/fitter_cache.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/fitter_internals.h"
#include "datasets/experiment_measures.h"
#include "test_data.h"

namespace aam25d {
namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

Eigen::Matrix3Xd centred(const Eigen::Matrix3Xd& s) { return s.colwise() - s.rowwise().mean(); }

struct CameraScore {
  int converged = 0;                      // within 1 px RMS of the true landmarks
  std::vector<double> absolute, centred;  // eq. 50, mm, of the converged fits
  std::vector<double> any_absolute;       // eq. 50 of every fit that did not diverge
};

// The instance `depth` times as far from the camera (the same image position and, for a camera
// of `depth` times the focal length, the same image size).
ModelInstance atDepth(ModelInstance instance, double depth) {
  instance.pose.t *= depth;
  return instance;
}

// Each instance, `depth` times as far, rendered by `image_camera` and fitted with the model
// through `fit_camera`, from the same eq. 48-49 start (the true pose, parameters 0.5 sigma off).
CameraScore score(const Model& model, const Camera& image_camera, const Camera& fit_camera,
                  const std::vector<ModelInstance>& instances,
                  const std::vector<ModelInstance>& start_instances, double depth = 1.0) {
  const Model seen = withCamera(model, image_camera);
  const Fitter fitter(withCamera(model, fit_camera));
  std::vector<ModelInstance> truths, starts;
  for (size_t i = 0; i < instances.size(); ++i) {
    truths.push_back(atDepth(instances[i], depth));
    starts.push_back(atDepth(start_instances[i], depth));
  }
  CameraScore s;
  for (size_t i = 0; i < truths.size(); ++i) {
    const cv::Mat image = test::renderForTest(seen, truths[i], 100 + unsigned(i));
    const FitResult r =
        fitter.fit(image, InitialEstimate{starts[i].pose, starts[i].p, starts[i].lambda});
    const Eigen::Matrix3Xd truth = truths[i].pose.R * shapeInstance(model.pdm, truths[i].p) +
                                   truths[i].pose.t.replicate(1, model.vertexCount());
    if (r.status == FitStatus::kDiverged) continue;
    s.any_absolute.push_back(shapeRms3d(r.shape_camera, truth));
    if (pointRms(r.landmarks, instanceLandmarks(seen, truths[i])) > 1.0) continue;
    ++s.converged;
    s.absolute.push_back(shapeRms3d(r.shape_camera, truth));
    s.centred.push_back(shapeRms3d(centred(r.shape_camera), centred(truth)));
  }
  return s;
}

// The synthetic check: half and 1.6 times the focal length, another image size and
// aspect ratio with another principal point, other distortion. The faces are placed so that they
// have the size in the image they have in camera A's (depth times the focal ratio: the camera's
// handling, not the face's resolution, is under test). Each converges as often and recovers the
// 3D shape as well as camera A's own images, within 10 % (plus 0.2 mm for the noise of a few
// fits): eq. 50 centred, and absolute per unit of depth (the absolute error is mostly the
// distance's, which grows with it); the model fitted through A's camera to images of the
// half-focal camera recovers the shape measurably worse (the depth is off by the focal ratio).
TEST(WithCamera, FitsImagesOfAnotherCameraAsWellAsItsOwn) {
  const Model& model = test::fitFixtureModel();
  const Camera& A = model.camera;
  std::mt19937 rng(23);
  const int trials = test::quickMode() ? 4 : 10;
  std::vector<ModelInstance> truths, starts;
  for (int i = 0; i < trials; ++i) {
    truths.push_back(test::randomInstance(model, rng, 0.5, 0.5, -10.0 + 20.0 * (i % 3) / 2));
    starts.push_back(test::perturbed(model, truths.back(), 0.5, rng));
    starts.back().pose = truths.back().pose;
  }
  Camera half = A, twice = A, other = A, distorted = A;
  half.K(0, 0) *= 0.5;
  half.K(1, 1) *= 0.5;
  twice.K(0, 0) *= 1.6;  // 1.6: the face stays inside the 1024x768 frame
  twice.K(1, 1) *= 1.6;
  other.width = 800;
  other.height = 800;
  other.K << 1.2 * A.K(0, 0), 0, 399.5, 0, 1.1 * A.K(1, 1), 399.5, 0, 0, 1;
  distorted.D = Eigen::VectorXd(5);
  distorted.D << -0.25, 0.08, 0.001, -0.001, 0.0;

  const CameraScore own = score(model, A, A, truths, starts);
  ASSERT_GE(own.converged, trials - 1) << "camera A's own images";
  const double own_abs = median(own.absolute), own_cen = median(own.centred);
  std::printf("camera A: %d/%d converged, 3D %.2f mm absolute, %.2f mm centred\n", own.converged,
              trials, own_abs, own_cen);
  struct Other {
    const char* name;
    Camera camera;
    double depth;
  };
  const std::vector<Other> others = {{"half focal", half, 0.5},
                                     {"1.6x focal", twice, 1.6},
                                     {"800x800, other K", other, std::sqrt(1.2 * 1.1)},
                                     {"other distortion", distorted, 1.0}};
  for (const auto& [name, B, depth] : others) {
    const CameraScore s = score(model, B, B, truths, starts, depth);
    const double abs = median(s.absolute), cen = median(s.centred);
    std::printf(
        "%s: %d/%d converged, 3D %.2f mm absolute (%.2f per unit of depth), %.2f mm "
        "centred\n",
        name, s.converged, trials, abs, abs / depth, cen);
    EXPECT_GE(s.converged, own.converged - std::max(1, trials / 10)) << name;
    EXPECT_LE(abs / depth, 1.1 * own_abs + 0.2) << name;
    EXPECT_LE(cen, 1.1 * own_cen + 0.2) << name;
  }
  // The wrong camera: the half-focal camera's images fitted through A's.
  const CameraScore far = score(model, half, half, truths, starts);
  std::printf(
      "half focal at camera A's distances (half the face's image size): %d/%d, 3D %.2f "
      "mm absolute, %.2f centred\n",
      far.converged, trials, median(far.absolute), median(far.centred));
  const CameraScore wrong = score(model, half, A, truths, starts, 0.5);
  std::printf("half-focal images through camera A: %d/%d within 1 px, 3D %.2f mm absolute\n",
              wrong.converged, trials, median(wrong.any_absolute));
  ASSERT_FALSE(wrong.any_absolute.empty());
  EXPECT_GT(median(wrong.any_absolute), 5 * own_abs + 20);
}

// The fitting data of another camera made from a prepared one's (FitModel::forCamera, what the
// fitter cache does for each new image size) equals a fresh one's, bit for bit: the frame
// similarity, every level's smoothing, the whitened basis, ESFA's coupling (shared, not
// recomputed); and its fits are the fresh fitter's. A model of another frame is refused.
TEST(WithCamera, AnotherCamerasFitModelFromAPreparedOneIsAFreshOne) {
  const Model& model = test::fitFixtureModel();
  ASSERT_FALSE(model.coarse_levels.empty());
  const FitModel prepared(model);
  const RowMatrixXf& coupling = prepared.vertexCoupling();
  const Model other = withCamera(model, focalCamera(1400, 500, 380));
  const std::shared_ptr<const FitModel> shared = prepared.forCamera(other);
  const FitModel fresh(other);
  EXPECT_EQ(&shared->vertexCoupling(), &coupling) << "shared, not recomputed";
  EXPECT_EQ(shared->vertexCoupling(), fresh.vertexCoupling());
  EXPECT_EQ(shared->basis(), fresh.basis());
  EXPECT_EQ(shared->mean(), fresh.mean());
  EXPECT_EQ(shared->frameScale(), fresh.frameScale());
  EXPECT_NE(shared->frameScale(), prepared.frameScale());
  EXPECT_EQ(shared->model().camera.K, other.camera.K);
  ASSERT_EQ(shared->coarseLevels().size(), fresh.coarseLevels().size());
  for (size_t k = 0; k < fresh.coarseLevels().size(); ++k) {
    EXPECT_EQ(shared->coarseLevels()[k]->imageBlur(), fresh.coarseLevels()[k]->imageBlur());
    EXPECT_EQ(shared->coarseLevels()[k]->frameScale(), fresh.coarseLevels()[k]->frameScale());
    EXPECT_EQ(shared->coarseLevels()[k]->basis(), fresh.coarseLevels()[k]->basis());
  }

  Params params;
  params.algorithm = Algorithm::kEsfa;
  const Fitter from_shared = FitterInternals::sharing(shared, params);
  const Fitter from_fresh(other, params);
  ModelInstance truth;
  truth.pose = other.base_pose;
  truth.p = Eigen::VectorXd::Zero(other.shapeModeCount());
  truth.p[0] = 0.5 * std::sqrt(other.pdm.variances[0]);
  const cv::Mat image = test::renderForTest(other, truth, 7);
  InitialEstimate start{truth.pose, Eigen::VectorXd::Zero(other.shapeModeCount()), {}};
  const FitResult a = from_shared.fit(image, start), b = from_fresh.fit(image, start);
  ASSERT_EQ(a.landmarks.size(), b.landmarks.size());
  for (size_t i = 0; i < a.landmarks.size(); ++i) EXPECT_EQ(a.landmarks[i], b.landmarks[i]);
  EXPECT_EQ(a.iterations, b.iterations);

  Model moved = other;
  moved.base_mesh.vertices[0].x() += 1;
  EXPECT_THROW(prepared.forCamera(moved), Error);
}

// The model's own camera changes nothing; an invalid camera or a 2D model is refused.
TEST(WithCamera, OwnCameraIsTheSameModelAndBadCamerasAreRefused) {
  const Model& model = test::fitFixtureModel();
  const Model same = withCamera(model, model.camera);
  EXPECT_NEAR(same.base_mesh.scale, model.base_mesh.scale, 1e-12 * model.base_mesh.scale);
  EXPECT_LT((same.base_mesh.offset - model.base_mesh.offset).norm(), 1e-9);
  for (size_t i = 0; i < model.coarse_levels.size(); ++i)
    EXPECT_NEAR(same.coarse_levels[i].image_blur, model.coarse_levels[i].image_blur, 1e-12);
  Camera bad = model.camera;
  bad.K(0, 0) = 0;
  EXPECT_THROW(withCamera(model, bad), Error);
  bad = model.camera;
  bad.width = 0;
  EXPECT_THROW(withCamera(model, bad), Error);
  bad = model.camera;
  bad.D = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(withCamera(model, bad), Error);
  Model flat = model;
  flat.pdm2d.s0 = Eigen::VectorXd::Ones(2 * model.vertexCount());  // marks a 2D AAM
  ASSERT_TRUE(flat.is2d());
  EXPECT_THROW(withCamera(flat, model.camera), Error);
}

}  // namespace
}  // namespace aam25d
