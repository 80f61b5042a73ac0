// The 2D AAM baselines (PO 2D, SIC 2D): shape geometry, the warp Jacobian against finite
// differences, the inverse composition, and fits of renders with known parameters.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "aam2d_fixture.h"
#include "common/error.h"
#include "common/model_file.h"
#include "common/texture_frame.h"
#include "common/warp.h"
#include "datasets/landmark_io.h"
#include "datasets/model_render.h"
#include "datasets/synthetic_render.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "fitter/haar_face_detector.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/fitter_internals.h"
#include "fitter/internal/inverse_compositional.h"
#include "fitter/internal/shape2d.h"
#include "fitter/tracker.h"
#include "test_data.h"

namespace aam25d::test {
namespace {

namespace fs = std::filesystem;

TEST(Aam2dShape, ParametersOfAnInstanceAreRecoveredExactly) {
  const Model& m = model2d();
  ASSERT_TRUE(m.is2d());
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd p(m.pdm2d.modeCount());
    for (int i = 0; i < p.size(); ++i) p[i] = std::sqrt(m.pdm2d.variances[i]) * g(rng);
    const Eigen::Vector4d q = centredSimilarity(m, 0.8 + 0.1 * trial, 20 * g(rng));
    const Shape2dParameters r = shapeParameters2d(m.pdm2d, shapeInstance2d(m.pdm2d, p, q));
    EXPECT_LT((r.q - q).norm(), 1e-8 * q.norm());
    EXPECT_LT((r.p - p).norm(), 1e-8 * (1 + p.norm()));
  }
}

TEST(Aam2dShape, ModelFileRoundTripAndOrthonormalBasisCheck) {
  Model m = model2d();
  const std::string dir = makeScratchDir("aam2d");
  saveModel(m, dir + "/m.aam25d");
  const Model back = loadModel(dir + "/m.aam25d");
  ASSERT_TRUE(back.is2d());
  EXPECT_EQ(back.format_version, "1." + std::to_string(kModelFormatMinor));
  EXPECT_EQ((back.pdm2d.phi - m.pdm2d.phi).norm(), 0.0);
  EXPECT_EQ((back.pdm2d.similarity - m.pdm2d.similarity).norm(), 0.0);
  EXPECT_EQ(back.pdm.s0.size(), 0);
  m.pdm2d.phi.col(0) *= 1.01;  // no longer orthonormal
  try {
    saveModel(m, dir + "/bad.aam25d");
    FAIL() << "a non-orthonormal 2D basis was written";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("orthonormal"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir + "/bad.aam25d"));
}

// SD_j(x) = grad A0(x) . dW/dr_j against d/dr_j A0(W(x; r)) by central differences, where
// W(x; r) is the piecewise affine warp of the frame onto the base mesh moved by S r.
TEST(Aam2dWarp, SteepestDescentImagesMatchFiniteDifferences) {
  const Model& m = model2d();
  const FitModel fm(m);
  const TextureFrame& frame = fm.frame();
  // Bilinear lookups of A0 at the pixels' moved positions need A0 beyond the mesh: grow it.
  cv::Mat grey;
  cv::cvtColor(modelTexture(m, Eigen::VectorXd()), grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey, CV_32F);
  const RowMatrixXf sd = steepestDescent2d(fm, fm.meanGradient());
  const int v = m.pdm2d.vertexCount(), P = 4 + m.pdm2d.modeCount();
  Eigen::MatrixXd S(2 * v, P);
  S << m.pdm2d.similarity, m.pdm2d.phi;
  // Interior pixels only: the frame gradient is one-sided at the mesh border.
  std::vector<int> interior;
  for (int i = 0; i < frame.pixelCount(); ++i) {
    const int x = frame.pixels[i].x(), y = frame.pixels[i].y();
    if (frame.indexAt(x - 2, y) >= 0 && frame.indexAt(x + 2, y) >= 0 &&
        frame.indexAt(x, y - 2) >= 0 && frame.indexAt(x, y + 2) >= 0)
      interior.push_back(i);
  }
  ASSERT_GT(interior.size(), frame.pixelCount() / 2u);
  for (int j = 0; j < P; ++j) {
    // A step that moves the mesh by at most a tenth of a frame pixel.
    const double move = fm.frameScale() * S.col(j).cwiseAbs().maxCoeff();
    const double h = 0.1 / move;
    auto sampled = [&](double step) {
      std::vector<Eigen::Vector2d> verts(v);
      for (int k = 0; k < v; ++k)
        verts[k] =
            frame.vertices[k] + fm.frameScale() * step * Eigen::Vector2d(S(k, j), S(v + k, j));
      return sampleBilinear(grey, warpPositions(frame, verts));
    };
    const Eigen::VectorXf fd = (sampled(h) - sampled(-h)) / static_cast<float>(2 * h);
    double num = 0, den = 0;
    for (int i : interior) {
      num += std::pow(double(fd[i]) - sd(i, j), 2);
      den += std::pow(double(fd[i]), 2);
    }
    EXPECT_LT(std::sqrt(num / den), 0.08) << "parameter " << j;
  }
}

TEST(Aam2dCompose, ZeroIncrementKeepsTheShapeAndASimilarityIncrementComposesExactly) {
  const Model& m = model2d();
  const FitModel fm(m);
  const Eigen::Vector4d q = centredSimilarity(m, 1.1, 12);
  const std::vector<Eigen::Vector2d> current = shapeInstance2d(m.pdm2d, {}, q);
  const int P = 4 + m.pdm2d.modeCount();
  const std::vector<Eigen::Vector2d> same =
      composeInverseIncrement(fm, current, Eigen::VectorXd::Zero(P));
  for (size_t k = 0; k < current.size(); ++k) EXPECT_LT((same[k] - current[k]).norm(), 1e-9);
  // With p = 0 the current warp is one similarity N, so the composition is N(s0 - S_sim dq).
  Eigen::VectorXd dr = Eigen::VectorXd::Zero(P);
  dr.head<4>() << 3.0, -2.0, 1.5, 4.0;
  const std::vector<Eigen::Vector2d> composed = composeInverseIncrement(fm, current, dr);
  const Similarity2d N = similarityOf(m.pdm2d, q);
  const Eigen::VectorXd moved = m.pdm2d.s0 - m.pdm2d.similarity * dr.head<4>();
  const int v = m.pdm2d.vertexCount();
  for (int k = 0; k < v; ++k)
    EXPECT_LT((composed[k] - N.apply(Eigen::Vector2d(moved[k], moved[v + k]))).norm(), 1e-9);
}

TEST(Aam2dFit, AlgorithmAndModelKindMustAgree) {
  Params po;
  po.algorithm = Algorithm::kPo2d;
  EXPECT_THROW(Fitter(fitFixtureModel(), po), Error);
  Params esfa;
  EXPECT_THROW(Fitter(model2d(), esfa), Error);
  EXPECT_EQ(algorithmFromName("SIC2D"), Algorithm::kSic2d);
  EXPECT_TRUE(is2dAlgorithm(Algorithm::kPo2d));
  EXPECT_TRUE(isSimultaneous(Algorithm::kSic2d));
}

// Renders of known 2D instances; starts perturbed by eq. 48 (k = 1 on p) plus a small
// similarity error (2 px shift, 3 % scale, 3 degrees); converged within 1 px of the truth.
TEST(Aam2dFit, PoAndSicConvergeOnRendersOfKnownInstances) {
  const Model& m = model2d();
  const auto fm = std::make_shared<const FitModel>(m);
  Params po_params, sic_params;
  po_params.algorithm = Algorithm::kPo2d;
  sic_params.algorithm = Algorithm::kSic2d;
  po_params.max_iterations = sic_params.max_iterations = 60;
  const Fitter po = FitterInternals::sharing(fm, po_params);
  const Fitter sic = FitterInternals::sharing(fm, sic_params);
  const cv::Mat background =
      makeProceduralBackground(cv::Size(m.camera.width, m.camera.height), 11);
  std::mt19937 rng(21);
  std::normal_distribution<double> g(0, 1);
  const int trials = test::quickMode() ? 10 : 20;  // quick: the sanitizer run
  int po_ok = 0, sic_ok = 0;
  double sic_start = 0;
  for (int t = 0; t < trials; ++t) {
    Eigen::VectorXd p(m.pdm2d.modeCount()),
        lambda = Eigen::VectorXd::Zero(m.appearance.modeCount() + 2);
    for (int i = 0; i < p.size(); ++i) p[i] = 0.5 * std::sqrt(m.pdm2d.variances[i]) * g(rng);
    for (int i = 0; i < m.appearance.modeCount(); ++i)
      lambda[i] = 0.5 * std::sqrt(m.appearance.variances[i]) * g(rng);
    const Eigen::Vector4d q = centredSimilarity(m, 1.0, 5 * g(rng));
    const cv::Mat image = render2d(m, q, p, lambda, background);
    const std::vector<Eigen::Vector2d> truth = shapeInstance2d(m.pdm2d, p, q);

    const InitialEstimate start = perturbedStart2d(m, q, p, rng, g);
    sic_start += pointRms(shapeInstance2d(m.pdm2d, start.p, start.similarity), truth);
    const FitResult a = po.fit(image, start), b = sic.fit(image, start);
    po_ok += pointRms(a.landmarks, truth) <= 1.0;
    sic_ok += pointRms(b.landmarks, truth) <= 1.0;
  }
  std::printf("2D renders, %d trials (mean start RMS %.2f px): PO %d, SIC %d converged\n", trials,
              sic_start / trials, po_ok, sic_ok);
  EXPECT_GE(sic_ok, trials * 85 / 100);
  EXPECT_GE(po_ok, trials * 70 / 100);
}

// Video tracking with a 2D model: the next frame must start from this frame's similarity (a
// start at q = 0 would put a tiny mean shape at the image origin and force a re-detection).
TEST(Aam2dTracker, TheNextFrameStartsFromThePreviousSimilarity) {
  Params params;
  params.algorithm = Algorithm::kSic2d;
  const Fitter fitter(model2d(), params);
  const HaarFaceDetector detector;
  for (const std::string& path : fitFixtureCamera1Images()) {
    const cv::Mat image = cv::imread(path);
    Tracker tracker(fitter, detector);
    const TrackedFrame first = tracker.track(image);
    if (first.lost || first.fit.status == FitStatus::kNoFace) continue;
    const TrackedFrame second = tracker.track(image);
    EXPECT_FALSE(second.redetected) << path;
    EXPECT_LT(pointRms(second.fit.landmarks, first.fit.landmarks), 1.0) << path;
    return;
  }
  FAIL() << "no fixture capture was detected and fitted";
}

// aam25d-landmark --model: the 2D AAM as the builder's landmark source (the paper annotated its
// stereo pairs this way). Images copied without their landmark files; most written .pts must lie
// near the true landmarks (the Haar start on these renders is weak: a detection on the
// background gives a far-off fit, which the tool cannot tell from a face).
TEST(Aam2dLandmarkTool, FitsTheModelAndWritesItsLandmarks) {
  const Model& m = model2d();
  const std::string cam1 =
      fs::path(fitFixtureModelPath()).parent_path().string() + "/cap/faces/cam1";
  const std::string dir = makeScratchDir("aam2d-landmark") + "/images with space";
  fs::create_directories(dir);
  const std::string model_path =
      fs::path(cam1).parent_path().parent_path().parent_path().string() + "/face2d.aam25d";
  ASSERT_TRUE(fs::exists(model_path));
  for (int i = 0; i < 6; ++i) {
    const std::string stem = "face_00" + std::to_string(i);
    fs::copy_file(cam1 + "/" + stem + ".png", dir + "/" + stem + ".png");
  }
  std::string out;
  const int rc = runCommand(
      "'" + toolPath("aam25d-landmark") + "' --model '" + model_path + "' '" + dir + "'", &out);
  ASSERT_EQ(rc, 0) << out;
  std::vector<double> rms;
  for (int i = 0; i < 6; ++i) {
    const std::string stem = "face_00" + std::to_string(i);
    if (!fs::exists(dir + "/" + stem + ".pts")) continue;
    const Landmarks2D fitted = readLandmarks(dir + "/" + stem + ".pts", m.landmark_count);
    const Landmarks2D truth = readLandmarks(cam1 + "/" + stem + ".pts", m.landmark_count);
    EXPECT_EQ(fitted.scheme, m.landmark_scheme);
    rms.push_back(pointRms(fitted.points, truth.points));
  }
  ASSERT_GE(rms.size(), 3u) << out;
  std::sort(rms.begin(), rms.end());
  EXPECT_LT(rms[rms.size() / 2], 5.0) << "median point RMS of the written landmarks\n" << out;
  // A 2.5D-only algorithm for a 2D model is refused before anything is written.
  const std::string dir2 = makeScratchDir("aam2d-landmark-bad");
  fs::copy_file(cam1 + "/face_000.png", dir2 + "/face_000.png");
  EXPECT_NE(runCommand("'" + toolPath("aam25d-landmark") + "' --model '" + model_path +
                           "' --algorithm esfa '" + dir2 + "'",
                       &out),
            0);
  EXPECT_NE(out.find("2D AAM"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir2 + "/face_000.pts"));
}

}  // namespace
}  // namespace aam25d::test
