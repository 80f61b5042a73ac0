#include "fitter/internal/landmark_anchors.h"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <random>

#include "common/error.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "fitter/internal/parameter_prior.h"
#include "test_data.h"

namespace aam25d {
namespace {

// The anchors' Gauss-Newton step is the least-squares step of sqrt(c) (x_k + V_k d - d_k) = 0
// stacked over the anchored vertices, and only their rows of V count.
TEST(AnchorTerm, AddGivesTheLeastSquaresStepOfTheAnchorResiduals) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  const int v = 6, P = 5;
  Eigen::MatrixXd V(2 * v, P);
  for (Eigen::Index i = 0; i < V.size(); ++i) V.data()[i] = g(rng);
  std::vector<Eigen::Vector2d> x(v);
  for (Eigen::Vector2d& p : x) p = {100 + 10 * g(rng), 80 + 10 * g(rng)};
  const LandmarkAnchors anchors{{1, 3, 4}, {{101, 79}, {95, 90}, {110, 70}}, 2.0};
  const double scale = 8.0;  // c = 8 / 2^2 = 2
  const AnchorTerm term(anchors, scale, v);
  ASSERT_TRUE(term.active());
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(P, P);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(P);
  term.add(x, V, &H, &b);
  Eigen::MatrixXd A(6, P);
  Eigen::VectorXd y(6);
  for (int i = 0; i < 3; ++i) {
    const int k = anchors.vertices[i];
    A.middleRows(2 * i, 2) = std::sqrt(2.0) * V.middleRows(2 * k, 2);
    y.segment(2 * i, 2) = std::sqrt(2.0) * (anchors.points[i] - x[k]);
  }
  EXPECT_LT((H - A.transpose() * A).norm(), 1e-10);
  EXPECT_LT((H.ldlt().solve(b) - A.colPivHouseholderQr().solve(y)).norm(), 1e-9);
  // cost = c sum ||x_k - d_k||^2
  double expected = 0;
  for (int i = 0; i < 3; ++i)
    expected += 2.0 * (x[anchors.vertices[i]] - anchors.points[i]).squaredNorm();
  EXPECT_NEAR(term.cost(x), expected, 1e-9);
}

TEST(AnchorTerm, InactiveWithoutAnchorsOrWeightAndRefusesBadAnchors) {
  EXPECT_FALSE(AnchorTerm(LandmarkAnchors{}, 10.0, 5).active());
  EXPECT_FALSE(AnchorTerm(LandmarkAnchors{{0}, {{1, 1}}, 1.0}, 0.0, 5).active());
  EXPECT_THROW(AnchorTerm(LandmarkAnchors{{5}, {{1, 1}}, 1.0}, 1.0, 5), Error);
  EXPECT_THROW(AnchorTerm(LandmarkAnchors{{0, 1}, {{1, 1}}, 1.0}, 1.0, 5), Error);
  EXPECT_THROW(AnchorTerm(LandmarkAnchors{{0}, {{1, 1}}, 0.0}, 1.0, 5), Error);
}

// On a render of the model's own instance: anchors at the true positions of a few vertices keep
// a fit from a perturbed start at least as near the truth as without them, and anchors moved
// 4 px to the right pull those vertices to the right; at --prior 0 they weigh nothing. The
// fixture's renders are nearly noise-free (a small sigma^2, a small prior weight), so the
// anchors are made sharp (0.1 px) to weigh against the image.
TEST(LandmarkAnchors, PullTheFitTowardsTheAnchoredPoints) {
  const Model& model = test::fitFixtureModel();
  std::mt19937 rng(41);
  const ModelInstance truth = test::randomInstance(model, rng);
  const cv::Mat image = test::renderForTest(model, truth, 91);
  const std::vector<Eigen::Vector2d> truth_2d = instanceLandmarks(model, truth);
  const ModelInstance perturbed = test::perturbed(model, truth, 1.0, rng);
  InitialEstimate start{perturbed.pose, perturbed.p, perturbed.lambda};
  const Fitter fitter(model);
  const FitResult plain = fitter.fit(image, start);
  LandmarkAnchors anchors;
  anchors.sd_px = 0.1;
  for (int k = 0; k < model.vertexCount(); k += 7) {
    anchors.vertices.push_back(k);
    anchors.points.push_back(truth_2d[k]);
  }
  start.anchors = anchors;
  const FitResult anchored = fitter.fit(image, start);
  EXPECT_LE(pointRms(anchored.landmarks, truth_2d), pointRms(plain.landmarks, truth_2d) + 0.05);

  for (Eigen::Vector2d& p : start.anchors.points) p.x() += 4;
  const FitResult pulled = fitter.fit(image, start);
  double shift = 0;
  for (int k : anchors.vertices) shift += pulled.landmarks[k].x() - plain.landmarks[k].x();
  shift /= anchors.vertices.size();
  EXPECT_GT(shift, 1.0);
  EXPECT_LT(shift, 4.5);
  std::printf("anchors moved 4 px: the anchored vertices moved %.2f px\n", shift);

  Params ml;
  ml.prior_weight = 0;
  const Fitter ml_fitter(model, ml);
  InitialEstimate no_anchors = start;
  no_anchors.anchors = {};
  EXPECT_EQ(ml_fitter.fit(image, start).landmarks, ml_fitter.fit(image, no_anchors).landmarks);
}

}  // namespace
}  // namespace aam25d
