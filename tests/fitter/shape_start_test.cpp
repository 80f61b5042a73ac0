#include "fitter/shape_start.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "aam2d_fixture.h"
#include "common/contour_slide.h"
#include "common/error.h"
#include "common/pdm.h"
#include "fit_fixture.h"
#include "fitter/initial_estimate.h"
#include "fitter/internal/pose.h"
#include "fitter/internal/shape2d.h"

namespace aam25d {
namespace {

// A shape one standard deviation out along every mode, alternating in sign.
Eigen::VectorXd oneSigmaShape(const Eigen::VectorXd& variances) {
  Eigen::VectorXd p(variances.size());
  for (int j = 0; j < p.size(); ++j) p[j] = (j % 2 ? -1.0 : 1.0) * std::sqrt(variances[j]);
  return p;
}

RigidTransform turnedPose(const Model& model) {
  RigidTransform pose = model.base_pose;
  pose.R = Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitY()).toRotationMatrix() *
           Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitX()).toRotationMatrix() * pose.R;
  pose.t += Eigen::Vector3d(10, -5, 30);
  return pose;
}

// The model's landmarks of shape p at `pose` (PDM -> camera): its contour slid to the pose's
// silhouette (common/contour_slide.h), as the start fits them.
std::vector<Eigen::Vector2d> landmarksAt(const Model& model, const RigidTransform& pose,
                                         const Eigen::VectorXd& p) {
  return projectPoints(model.camera, pose,
                       slidShape(model.contour_curves, shapeInstance(model.pdm, p), pose));
}

// Every 3rd vertex, as another landmarker's shared points would be.
std::vector<int> someVertices(int v) {
  std::vector<int> out;
  for (int k = 0; k < v; k += 3) out.push_back(k);
  return out;
}

// The analytic Jacobian of the 2.5D cost against central differences, in every column: the
// rotation increment applied on the left, the translation, each shape mode.
TEST(ShapeStart, JacobianMatchesFiniteDifferences) {
  Model sliding = test::fitFixtureModel();
  sliding.contour_curves = contourCurvesOf(sliding);
  ASSERT_FALSE(sliding.contour_curves.empty());
  for (const Model* with : {&test::fitFixtureModel(), static_cast<const Model*>(&sliding)}) {
    SCOPED_TRACE(with->contour_curves.empty() ? "fixed contour" : "sliding contour");
    const Model& model = *with;
    const RigidTransform pose = turnedPose(model);
    const Eigen::VectorXd p = 0.5 * oneSigmaShape(model.pdm.variances);
    const std::vector<int> vertices = someVertices(model.vertexCount());
    std::vector<Eigen::Vector2d> points;
    const std::vector<Eigen::Vector2d> all =
        projectPoints(model.camera, model.base_pose, shapeInstance(model.pdm, Eigen::VectorXd()));
    for (int k : vertices) points.push_back(all[k]);
    Eigen::MatrixXd J;
    shapeStartResiduals(model, vertices, points, 2.0, pose, p, &J);
    const int m = model.pdm.modeCount();
    ASSERT_EQ(J.cols(), 6 + m);
    const double h = 1e-6;
    for (int c = 0; c < 6 + m; ++c) {
      auto at = [&](double step) {
        RigidTransform q = pose;
        Eigen::VectorXd pp = p;
        if (c < 3)
          q.R = rotationFromVector(step * Eigen::Vector3d::Unit(c)) * pose.R;
        else if (c < 6)
          q.t[c - 3] += step;
        else
          pp[c - 6] += step;
        return shapeStartResiduals(model, vertices, points, 2.0, q, pp);
      };
      const Eigen::VectorXd numeric = (at(h) - at(-h)) / (2 * h);
      EXPECT_LT((numeric - J.col(c)).norm(), 1e-5 * (1 + numeric.norm())) << "column " << c;
    }
  }
  // The turned pose slides the sliding fixture's far cheek: the residuals differ.
  const RigidTransform pose = turnedPose(sliding);
  const std::vector<int> vertices = someVertices(sliding.vertexCount());
  const std::vector<Eigen::Vector2d> points(vertices.size(), Eigen::Vector2d(320, 240));
  const Eigen::VectorXd p = Eigen::VectorXd::Zero(sliding.pdm.modeCount());
  EXPECT_GT((shapeStartResiduals(sliding, vertices, points, 2.0, pose, p) -
             shapeStartResiduals(test::fitFixtureModel(), vertices, points, 2.0, pose, p))
                .cwiseAbs()
                .maxCoeff(),
            0.5);
}

// Exact projections of a known shape under a known pose: with little noise the start recovers
// both (the prior barely pulls), from a third of the vertices; the mean-shape start cannot.
TEST(ShapeStart, RecoversTheShapeAndPoseOfExactPoints25d) {
  const Model& model = test::fitFixtureModel();
  const RigidTransform pose = turnedPose(model);
  const Eigen::VectorXd p = oneSigmaShape(model.pdm.variances);
  const std::vector<Eigen::Vector2d> all = landmarksAt(model, pose, p);
  const std::vector<int> vertices = someVertices(model.vertexCount());
  std::vector<Eigen::Vector2d> points;
  for (int k : vertices) points.push_back(all[k]);
  const InitialEstimate e = initialEstimateWithShape(model, vertices, points, 0.01);
  ASSERT_EQ(e.p.size(), p.size());
  const double sd = std::sqrt(model.pdm.variances.maxCoeff());
  EXPECT_LT((e.p - p).cwiseAbs().maxCoeff(), 0.05 * sd);
  EXPECT_LT((e.pose.t - pose.t).norm(), 0.5);                              // mm
  EXPECT_LT(rotationVector(e.pose.R * pose.R.transpose()).norm(), 0.002);  // rad
  // Every vertex lands on its projection, the ones not given too.
  const std::vector<Eigen::Vector2d> fitted = landmarksAt(model, e.pose, e.p);
  double worst = 0, worst_mean = 0;
  const InitialEstimate mean = initialEstimateFromPoints(model, vertices, points);
  const std::vector<Eigen::Vector2d> at_mean = landmarksAt(model, mean.pose, Eigen::VectorXd());
  for (int k = 0; k < model.vertexCount(); ++k) {
    worst = std::max(worst, (fitted[k] - all[k]).norm());
    worst_mean = std::max(worst_mean, (at_mean[k] - all[k]).norm());
  }
  EXPECT_LT(worst, 0.1);  // px
  EXPECT_GT(worst_mean, 10 * worst);
}

// A large noise lets the prior win: the shape shrinks toward the mean, never past it.
TEST(ShapeStart, ThePriorShrinksTheShapeAsTheNoiseGrows) {
  const Model& model = test::fitFixtureModel();
  const RigidTransform pose = turnedPose(model);
  const Eigen::VectorXd p = oneSigmaShape(model.pdm.variances);
  const std::vector<Eigen::Vector2d> all = landmarksAt(model, pose, p);
  std::vector<int> vertices(model.vertexCount());
  for (int k = 0; k < model.vertexCount(); ++k) vertices[k] = k;
  auto distance = [&](double noise) {
    const Eigen::VectorXd q = initialEstimateWithShape(model, vertices, all, noise).p;
    return q.cwiseQuotient(model.pdm.variances.cwiseSqrt()).norm();
  };
  const double exact = p.cwiseQuotient(model.pdm.variances.cwiseSqrt()).norm();
  const double small = distance(0.1), medium = distance(3), large = distance(1000);
  EXPECT_NEAR(small, exact, 0.02 * exact);
  EXPECT_LT(medium, small);
  EXPECT_LT(large, 0.05 * exact);
  EXPECT_THROW(initialEstimateWithShape(model, vertices, all, 0), Error);
  EXPECT_THROW(initialEstimateWithShape(model, vertices, all, NAN), Error);
  EXPECT_THROW(initialEstimateWithShape(model, {0, 1, 2}, {all[0], all[1], all[2]}, 1), Error);
}

// The 2D AAM: a known instance N(s0 + Phi p; q) from a third of its vertices.
TEST(ShapeStart, RecoversTheShapeAndSimilarityOfExactPoints2d) {
  const Model& model = test::model2d();
  const Eigen::VectorXd p = 0.8 * oneSigmaShape(model.pdm2d.variances);
  const Eigen::Vector4d q = test::centredSimilarity(model, 0.9, 12, {5, -3});
  const std::vector<Eigen::Vector2d> all = shapeInstance2d(model.pdm2d, p, q);
  const std::vector<int> vertices = someVertices(model.vertexCount());
  std::vector<Eigen::Vector2d> points;
  for (int k : vertices) points.push_back(all[k]);
  const InitialEstimate e = initialEstimateWithShape(model, vertices, points, 0.01);
  ASSERT_EQ(e.p.size(), p.size());
  const std::vector<Eigen::Vector2d> fitted = shapeInstance2d(model.pdm2d, e.p, e.similarity);
  double worst = 0;
  for (int k = 0; k < model.vertexCount(); ++k)
    worst = std::max(worst, (fitted[k] - all[k]).norm());
  EXPECT_LT(worst, 0.05);  // px
  const InitialEstimate mean = initialEstimateFromPoints(model, vertices, points);
  EXPECT_EQ(mean.p.size(), 0);
}

}  // namespace
}  // namespace aam25d
