// The combined 2D+3D AAM (PO 2D+3D, SIC 2D+3D): the constraint's Jacobians against finite
// differences, the 3D start, the model file's 3D shapes, and fits of renders of projected 3D
// instances whose 2D shape must end a projection of the fitted 3D shape.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <filesystem>
#include <functional>
#include <random>

#include "aam2d_fixture.h"
#include "common/error.h"
#include "common/model_file.h"
#include "datasets/synthetic_render.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "fitter/internal/constraint_2d3d.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/fitter_internals.h"
#include "fitter/internal/inverse_compositional.h"
#include "fitter/internal/shape2d.h"
#include "test_data.h"

namespace aam25d::test {
namespace {

namespace fs = std::filesystem;

// A 3D state of the fixture's metric PDM that projects the face near the image centre at the
// fixture camera's scale, turned by `yaw_deg`.
Shape3dState projectedState(const Model& m, std::mt19937& rng, double shape_sd, double yaw_deg) {
  std::normal_distribution<double> g(0, 1);
  Shape3dState s;
  s.p3.resize(m.shape3d.modeCount());
  for (int i = 0; i < s.p3.size(); ++i)
    s.p3[i] = shape_sd * std::sqrt(m.shape3d.variances[i]) * g(rng);
  const Model& metric = fitFixtureModel();
  s.camera.R = metric.base_pose.R *
               Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  s.camera.scale = metric.camera.K(0, 0) / metric.base_pose.t.z();
  s.camera.t = Eigen::Vector2d(0.5 * m.camera.width, 0.5 * m.camera.height);
  return s;
}

std::vector<Eigen::Vector2d> projected(const Model& m, const Shape3dState& s) {
  return s.camera.project(shape3dInstance(m.shape3d, s.p3));
}

// model2d3d() with 2D shape modes that span the projections of its 3D shapes, as a 2D+3D model
// whose 2D and 3D shapes agree: the PCA of the similarity-aligned projections of 400 random 3D
// instances (yaw up to 25 degrees, pitch up to 15), 99.9 % of their variance. s0, the similarity
// basis, the mesh and the appearance stay model2d()'s.
const Model& projectionSpanningModel() {
  static const Model model = [] {
    Model m = model2d3d();
    std::mt19937 rng(77);
    std::uniform_real_distribution<double> u(-1, 1);
    const int v = m.pdm2d.vertexCount(), samples = 400;
    Eigen::MatrixXd D(2 * v, samples);
    for (int i = 0; i < samples; ++i) {
      Shape3dState s = projectedState(m, rng, 1.0, 25 * u(rng));
      s.camera.R =
          s.camera.R *
          Eigen::AngleAxisd(15 * u(rng) * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
      const std::vector<Eigen::Vector2d> x = projected(m, s);
      const Similarity2d N = similarityOf(m.pdm2d, shapeParameters2d(m.pdm2d, x, false).q);
      const Eigen::Matrix2d Ainv = N.A.inverse();
      for (int k = 0; k < v; ++k) {
        const Eigen::Vector2d y = Ainv * (x[k] - N.t);
        D(k, i) = y.x() - m.pdm2d.s0[k];
        D(v + k, i) = y.y() - m.pdm2d.s0[v + k];
      }
    }
    D -= m.pdm2d.similarity * (m.pdm2d.similarity.transpose() * D);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(D, Eigen::ComputeThinU);
    const Eigen::VectorXd var = svd.singularValues().array().square() / samples;
    int k = 0;
    for (double kept = 0; k < var.size() && kept < 0.999 * var.sum(); ++k) kept += var[k];
    m.pdm2d.phi = svd.matrixU().leftCols(k);
    m.pdm2d.variances = var.head(k);
    for (CoarseLevel& l : m.coarse_levels) l.shape_modes = std::min(l.shape_modes, k);
    return m;
  }();
  return model;
}

// The largest relative error of J's columns against central differences: moved(j, step) is the
// function after parameter j moved by `step`, h(j) the step for parameter j.
double worstColumnError(const Eigen::MatrixXd& J,
                        const std::function<Eigen::VectorXd(int, double)>& moved,
                        const std::function<double(int)>& h) {
  double worst = 0;
  for (int j = 0; j < J.cols(); ++j) {
    const Eigen::VectorXd fd = (moved(j, h(j)) - moved(j, -h(j))) / (2 * h(j));
    worst = std::max(worst, (fd - J.col(j)).norm() / std::max(1e-9, fd.norm()));
  }
  return worst;
}

double rmsOf(const Eigen::VectorXd& F) { return std::sqrt(F.squaredNorm() / (F.size() / 2)); }

// G = d s(r o dr^-1)/d dr against central differences of the whole update: composition, the
// parameters read back, the instance.
TEST(Aam2d3dConstraint, UpdateJacobianMatchesFiniteDifferences) {
  const Model& m = model2d3d();
  const FitModel fm(m);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  Eigen::VectorXd p(m.pdm2d.modeCount());
  for (int i = 0; i < p.size(); ++i) p[i] = 0.7 * std::sqrt(m.pdm2d.variances[i]) * g(rng);
  const Eigen::Vector4d q = centredSimilarity(m, 1.15, 14);
  const std::vector<Eigen::Vector2d> now = shapeInstance2d(m.pdm2d, p, q);
  const Eigen::MatrixXd G = updateJacobian2d(fm, now);
  const int P = 4 + m.pdm2d.modeCount();
  ASSERT_EQ(G.cols(), P);
  const double worst = worstColumnError(
      G,
      [&](int j, double step) {
        Eigen::VectorXd dr = Eigen::VectorXd::Zero(P);
        dr[j] = step;
        const Shape2dParameters r =
            shapeParameters2d(m.pdm2d, composeInverseIncrement(fm, now, dr));
        return stackedPoints2d(shapeInstance2d(m.pdm2d, r.p, r.q));
      },
      [](int) { return 1e-4; });
  std::printf("update Jacobian: worst relative column error %.2e over %d parameters\n", worst, P);
  EXPECT_LT(worst, 1e-5);
}

// dF/dtheta against central differences of theta's own update (p3 +=, R <- R exp([w]x), ...).
TEST(Aam2d3dConstraint, Jacobian3dMatchesFiniteDifferences) {
  const Model& m = model2d3d();
  std::mt19937 rng(9);
  const Shape3dState s = projectedState(m, rng, 0.8, 20);
  const std::vector<Eigen::Vector2d> shape2d =
      shapeInstance2d(m.pdm2d, {}, centredSimilarity(m, 1, 0));
  const Eigen::MatrixXd J = constraintJacobian3d(m.shape3d, s);
  const int Q = constraintParameterCount(m.shape3d);
  ASSERT_EQ(J.cols(), Q);
  const double worst = worstColumnError(
      J,
      [&](int j, double step) {
        Shape3dState moved = s;
        Eigen::VectorXd d = Eigen::VectorXd::Zero(Q);
        d[j] = step;
        apply3dIncrement(d, &moved);
        return constraintResidual(m.shape3d, shape2d, moved);
      },
      [&](int j) { return 1e-6 * (j == m.shape3d.modeCount() + 3 ? s.camera.scale : 1.0); });
  std::printf("3D Jacobian: worst relative column error %.2e over %d parameters\n", worst, Q);
  EXPECT_LT(worst, 1e-5);
}

// The 3D start of a fit: the projection of a known 3D instance places the model onto it.
TEST(Aam2d3dConstraint, StartFitsTheProjectionOfAKnownInstance) {
  const Model& m = model2d3d();
  std::mt19937 rng(17);
  for (double yaw : {0.0, 25.0}) {
    const Shape3dState truth = projectedState(m, rng, 0.8, yaw);
    const std::vector<Eigen::Vector2d> image = projected(m, truth);
    const Shape3dState fit = fitShape3dToPoints(m.shape3d, image, 0.01);
    const double rms = rmsOf(constraintResidual(m.shape3d, image, fit));
    const double angle = Eigen::AngleAxisd(fit.camera.R.transpose() * truth.camera.R).angle();
    std::printf(
        "yaw %.0f: start %.4f px from the projection, rotation off %.3f deg, scale %.4f "
        "(true %.4f)\n",
        yaw, rms, angle * 180 / M_PI, fit.camera.scale, truth.camera.scale);
    EXPECT_LT(rms, 0.05);
    EXPECT_LT(angle * 180 / M_PI, 1.0);
    EXPECT_NEAR(fit.camera.scale / truth.camera.scale, 1.0, 0.01);
  }
}

TEST(Aam2d3dModel, FileRoundTripAndItsChecks) {
  const std::string dir = makeScratchDir("aam2d3d");
  Model m = model2d3d();
  saveModel(m, dir + "/m.aam25d");
  const Model back = loadModel(dir + "/m.aam25d");
  EXPECT_EQ(back.shape3d_source, "metric");
  EXPECT_EQ((back.shape3d.phi - m.shape3d.phi).norm(), 0.0);
  EXPECT_EQ((back.shape3d.s0 - m.shape3d.s0).norm(), 0.0);
  EXPECT_EQ((back.shape3d.variances - m.shape3d.variances).norm(), 0.0);
  // A 2D model without them reads back without them; a 2.5D model may not hold them.
  EXPECT_FALSE(loadModel(fitFixtureModelPath()).has3dShapeFor2d());
  Model metric = fitFixtureModel();
  metric.shape3d = m.shape3d;
  metric.shape3d_source = "metric";
  auto refused = [&](const Model& bad, const std::string& expected) {
    try {
      saveModel(bad, dir + "/bad.aam25d");
      ADD_FAILURE() << "written: " << expected;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir + "/bad.aam25d"));
  };
  refused(metric, "only a 2D model");
  Model skew = m;
  skew.shape3d.phi.col(0) *= 1.01;
  refused(skew, "not orthonormal");
  Model unnamed = m;
  unnamed.shape3d_source = "guess";
  refused(unnamed, "neither em-ppca nor metric");
  Model wrong = m;
  wrong.shape3d.s0.conservativeResize(wrong.shape3d.s0.size() - 3);
  refused(wrong, "disagree");
}

TEST(Aam2d3dFit, NeedsA2dModelWith3dShapes) {
  Params params;
  params.algorithm = Algorithm::kPo2d3d;
  try {
    Fitter fitter(model2d(), params);
    FAIL() << "a 2D model without 3D shapes was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--nrsfm"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Fitter(fitFixtureModel(), params), Error);  // a 2.5D model
  params.constraint_weight = 0;
  EXPECT_THROW(Fitter(model2d3d(), params), Error);
  EXPECT_EQ(algorithmFromName("SIC2D3D"), Algorithm::kSic2d3d);
  EXPECT_TRUE(uses3dConstraint(Algorithm::kPo2d3d));
  EXPECT_FALSE(uses3dConstraint(Algorithm::kSic2d));
}

// Renders of the 2D instances nearest to projected 3D instances (yaw up to 20 degrees) of a
// model whose 2D modes span those projections;
// starts as the 2D baselines' test (eq. 48 with k = 1 on p, 2 px, 3 %, 3 degrees). A converged
// fit lands within 1 px of the truth, and its 2D shape is a projection of its 3D shape.
TEST(Aam2d3dFit, PoAndSicConvergeToProjectionsOfTheir3dShapes) {
  const Model& m = projectionSpanningModel();
  const auto fm = std::make_shared<const FitModel>(m);
  Params po_params, sic_params;
  po_params.algorithm = Algorithm::kPo2d3d;
  sic_params.algorithm = Algorithm::kSic2d3d;
  po_params.max_iterations = sic_params.max_iterations = 60;
  const Fitter po = FitterInternals::sharing(fm, po_params);
  const Fitter sic = FitterInternals::sharing(fm, sic_params);
  Params po2_params = po_params, sic2_params = sic_params;
  po2_params.algorithm = Algorithm::kPo2d;
  sic2_params.algorithm = Algorithm::kSic2d;
  const Fitter po2 = FitterInternals::sharing(fm, po2_params);
  const Fitter sic2 = FitterInternals::sharing(fm, sic2_params);
  int po2_ok = 0, sic2_ok = 0;
  const cv::Mat background =
      makeProceduralBackground(cv::Size(m.camera.width, m.camera.height), 13);
  std::mt19937 rng(31);
  std::normal_distribution<double> g(0, 1);
  const int trials = quickMode() ? 6 : 16;  // quick: the sanitizer run
  int po_ok = 0, sic_ok = 0;
  double gap = 0, worst_projection = 0;
  for (int t = 0; t < trials; ++t) {
    const Shape3dState truth3d = projectedState(m, rng, 0.5, 20 * (2.0 * t / (trials - 1) - 1));
    const Shape2dParameters r = shapeParameters2d(m.pdm2d, projected(m, truth3d));
    const std::vector<Eigen::Vector2d> truth = shapeInstance2d(m.pdm2d, r.p, r.q);
    gap += std::sqrt(constraintResidual(m.shape3d, truth, truth3d).squaredNorm() / truth.size());
    Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m.appearance.modeCount() + 2);
    for (int i = 0; i < m.appearance.modeCount(); ++i)
      lambda[i] = 0.5 * std::sqrt(m.appearance.variances[i]) * g(rng);
    const cv::Mat image = render2d(m, r.q, r.p, lambda, background);

    const InitialEstimate start = perturbedStart2d(m, r.q, r.p, rng, g);
    po2_ok += pointRms(po2.fit(image, start).landmarks, truth) <= 1.0;
    sic2_ok += pointRms(sic2.fit(image, start).landmarks, truth) <= 1.0;
    for (const Fitter* f : {&po, &sic}) {
      const FitResult fit = f->fit(image, start);
      ASSERT_EQ(fit.p3d.size(), m.shape3d.modeCount());
      ASSERT_EQ(fit.shape_camera.cols(), m.vertexCount());
      const bool ok = pointRms(fit.landmarks, truth) <= 1.0;
      (f == &po ? po_ok : sic_ok) += ok;
      if (!ok) continue;
      double sum = 0;  // the 2D shape against the projection of the 3D one (x, y of shape_camera)
      for (int k = 0; k < m.vertexCount(); ++k)
        sum += (fit.landmarks[k] - fit.shape_camera.col(k).head<2>()).squaredNorm();
      worst_projection = std::max(worst_projection, std::sqrt(sum / m.vertexCount()));
    }
  }
  std::printf(
      "2D+3D renders, %d trials (2D model's gap to the projected truth %.2f px): PO %d, "
      "SIC %d converged (PO 2D %d, SIC 2D %d); converged 2D shapes at most %.3f px from "
      "their 3D projection\n",
      trials, gap / trials, po_ok, sic_ok, po2_ok, sic2_ok, worst_projection);
  EXPECT_GE(sic_ok, trials * 85 / 100);
  EXPECT_GE(po_ok, trials * 80 / 100);
  EXPECT_LT(worst_projection, 0.5);
}

}  // namespace
}  // namespace aam25d::test
