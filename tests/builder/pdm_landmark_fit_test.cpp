#include "builder/pdm_landmark_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <random>

#include "common/error.h"
#include "common/pdm.h"
#include "random_pdm_fixture.h"

namespace aam25d {
namespace {

using test::randomPdm;

Camera testCamera() {
  Camera camera;
  camera.K << 820, 0, 322, 0, 815, 238, 0, 0, 1;
  camera.D.resize(5);
  camera.D << -0.12, 0.08, 0.001, -0.0015, 0.0;
  camera.width = 640;
  camera.height = 480;
  return camera;
}

RigidTransform truePose() {
  RigidTransform pose;
  pose.R = (Eigen::AngleAxisd(30 * M_PI / 180, Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(-8 * M_PI / 180, Eigen::Vector3d::UnitX()) *
            Eigen::AngleAxisd(4 * M_PI / 180, Eigen::Vector3d::UnitZ()))
               .toRotationMatrix();
  pose.t << 15, -10, 700;
  return pose;
}

Landmarks2D project(const ShapeModel& pdm, const Camera& camera, const RigidTransform& pose,
                    const Eigen::VectorXd& p, double noise_px, std::mt19937& rng) {
  Landmarks2D lm;
  lm.points = projectPoints(camera, pose, shapeInstance(pdm, p));
  lm.source = "synthetic.pts";
  std::normal_distribution<double> g(0, noise_px);
  if (noise_px > 0)
    for (auto& x : lm.points) x += Eigen::Vector2d(g(rng), g(rng));
  return lm;
}

double angleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180 / M_PI;
}

TEST(PdmLandmarkFit, RecoversShapeAndPoseFromExactProjections) {
  std::mt19937 rng(3);
  const ShapeModel pdm = randomPdm(rng, 58, 4);
  const Camera camera = testCamera();
  Eigen::VectorXd p_true(4);
  p_true << 25, -18, 9, 6;  // about 1.2, 0.9, 0.9, 1.2 standard deviations
  const Landmarks2D lm = project(pdm, camera, truePose(), p_true, 0, rng);
  PdmFitOptions options;
  options.prior_weight = 0;  // exact data: the prior would only bias p
  const PdmFit fit = fitPdmToLandmarks(pdm, camera, lm, options);
  EXPECT_TRUE(fit.converged);
  EXPECT_LT(fit.rms_px, 1e-6);
  EXPECT_LT((fit.p - p_true).cwiseAbs().maxCoeff(), 1e-4) << fit.p.transpose();
  EXPECT_LT((fit.pose.R - truePose().R).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT((fit.pose.t - truePose().t).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(PdmLandmarkFit, NoisyLandmarksGiveNoiseLevelResidualAndAccuratePose) {
  std::mt19937 rng(8);
  const ShapeModel pdm = randomPdm(rng, 58, 4);
  const Camera camera = testCamera();
  Eigen::VectorXd p_true(4);
  p_true << -15, 12, -10, 4;
  const double noise = 0.5;
  const Landmarks2D lm = project(pdm, camera, truePose(), p_true, noise, rng);
  const PdmFit fit = fitPdmToLandmarks(pdm, camera, lm);  // default prior, 4 px^2
  EXPECT_TRUE(fit.converged);
  // Point-distance RMS of 2D Gaussian noise is sqrt(2) sigma, less the fitted degrees of freedom.
  const double expected = noise * std::sqrt(2.0 * (1.0 - 10.0 / (2 * 58)));
  EXPECT_NEAR(fit.rms_px, expected, 0.2 * expected);
  EXPECT_LT(angleDeg(fit.pose.R, truePose().R), 1.0);
  EXPECT_LT((fit.pose.t - truePose().t).norm(), 15.0);  // mm, at 700 mm: depth is the weak axis
  // 3D shape (eq. 50) close to the truth.
  const Points3 error = shapeInstance(pdm, fit.p) - shapeInstance(pdm, p_true);
  EXPECT_LT(std::sqrt(error.squaredNorm() / 58), 2.0);
}

TEST(PdmLandmarkFit, ZeroWeightIgnoresAGrossOutlier) {
  std::mt19937 rng(4);
  const ShapeModel pdm = randomPdm(rng, 40, 3);
  const Camera camera = testCamera();
  const Eigen::VectorXd p_true = Eigen::Vector3d(10, -5, 3);
  Landmarks2D lm = project(pdm, camera, truePose(), p_true, 0, rng);
  lm.points[7] += Eigen::Vector2d(60, -40);
  PdmFitOptions options;
  options.prior_weight = 0;
  options.landmark_weights = Eigen::VectorXd::Ones(40);
  options.landmark_weights[7] = 0;
  const PdmFit fit = fitPdmToLandmarks(pdm, camera, lm, options);
  EXPECT_LT((fit.p - p_true).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT(fit.rms_px, 1e-6);  // over the weighted landmarks only
}

TEST(PdmLandmarkFit, RejectsMismatchedInput) {
  std::mt19937 rng(1);
  const ShapeModel pdm = randomPdm(rng, 30, 2);
  const Camera camera = testCamera();
  Landmarks2D lm = project(pdm, camera, truePose(), Eigen::VectorXd::Zero(2), 0, rng);
  lm.points.pop_back();
  try {
    fitPdmToLandmarks(pdm, camera, lm);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("synthetic.pts"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("29 landmarks"), std::string::npos) << e.what();
  }
  lm = project(pdm, camera, truePose(), Eigen::VectorXd::Zero(2), 0, rng);
  PdmFitOptions options;
  options.landmark_weights = Eigen::VectorXd::Ones(5);
  EXPECT_THROW(fitPdmToLandmarks(pdm, camera, lm, options), Error);
  options.landmark_weights = -Eigen::VectorXd::Ones(30);
  EXPECT_THROW(fitPdmToLandmarks(pdm, camera, lm, options), Error);
}

}  // namespace
}  // namespace aam25d
