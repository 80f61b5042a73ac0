// Fitter::fitBest: several starts (a detector's boxes), the one the model explains best taken,
// the unexplained share it decides by (fitter/internal/normal_equations.h), and the start
// candidates of fitter/start_candidates.h built on them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "aam2d_fixture.h"
#include "common/error.h"
#include "common/model_levels.h"
#include "datasets/model_render.h"
#include "datasets/synthetic_render.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "fitter/initial_estimate.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/normal_equations.h"
#include "fitter/internal/shape2d.h"
#include "fitter/start_candidates.h"
#include "test_data.h"

namespace aam25d {
namespace {

// The truth's pose moved across the image by `widths` face widths (a box on the background).
InitialEstimate shiftedStart(const Model& model, const ModelInstance& truth, double widths) {
  const std::vector<Eigen::Vector2d> points = instanceLandmarks(model, truth);
  double lo = points[0].x(), hi = points[0].x();
  for (const Eigen::Vector2d& p : points) lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
  RigidTransform pose = truth.pose;
  pose.t.x() += widths * (hi - lo) * pose.t.z() / model.camera.K(0, 0);
  return InitialEstimate::fromPose(pose);
}

// For both noise models: textures in the fit's (for per-sample noise whitened) space.
class UnexplainedShare : public ::testing::TestWithParam<PixelNoise> {};

TEST_P(UnexplainedShare, ZeroForTheModelsOwnTexturesOneForNoise) {
  const FitModel fm(test::fitFixtureModel(), GetParam());
  ASSERT_EQ(fm.whitened(), GetParam() == PixelNoise::kPerSample);
  const int n = fm.sampleCount();
  EXPECT_NEAR(unexplainedShare(fm, fm.mean()), 0, 1e-5);
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(fm.appearanceCount());
  lambda[0] = 20;
  lambda[fm.appearanceCount() - 1] = -5;  // the offset (or gain) too
  EXPECT_NEAR(unexplainedShare(fm, appearanceInstance(fm, lambda, 1)), 0, 1e-4);
  std::mt19937 rng(3);
  std::normal_distribution<float> g(0, 1);
  Eigen::VectorXf noise(n);
  for (int i = 0; i < n; ++i) noise[i] = 128 + 30 * g(rng);
  fm.whiten(&noise);
  // A texture of independent noise: the 15 appearance directions of 25,000 explain nearly none.
  EXPECT_GT(unexplainedShare(fm, noise), 0.99);
  EXPECT_LE(unexplainedShare(fm, noise), 1.0);
  // The mean texture under weaker noise: between the two.
  const double mixed =
      unexplainedShare(fm, Eigen::VectorXf(fm.mean() + 0.2f * (noise.array() - 128).matrix()));
  EXPECT_GT(mixed, 0.05);
  EXPECT_LT(mixed, 0.95);
  // Scale free: the same texture at half the contrast.
  EXPECT_NEAR(unexplainedShare(fm, Eigen::VectorXf(0.5f * noise)), unexplainedShare(fm, noise),
              1e-4);
  Eigen::VectorXf constant = Eigen::VectorXf::Constant(n, 90);
  fm.whiten(&constant);
  EXPECT_TRUE(std::isinf(unexplainedShare(fm, constant)));
}

INSTANTIATE_TEST_SUITE_P(NoiseModels, UnexplainedShare,
                         ::testing::Values(PixelNoise::kUniform, PixelNoise::kPerSample),
                         [](const auto& info) {
                           return std::string(info.param == PixelNoise::kUniform ? "uniform"
                                                                                 : "per_sample");
                         });

// A render with one start on the face and one a face width and a half off it, on the
// background: whichever comes first, the face's start is taken and fits as fit() fits it.
TEST(FitterFitBest, TakesTheStartOnTheFaceWhereverItIsListed) {
  const Model& model = test::fitFixtureModel();
  const Fitter fitter(model);
  std::mt19937 rng(41);
  int trials = 0;
  for (int i = 0; i < 3; ++i) {
    const ModelInstance truth = test::randomInstance(model, rng);
    const cv::Mat image = test::renderForTest(model, truth, 70 + i);
    const InitialEstimate on_face = shiftedStart(model, truth, 0.04);
    const InitialEstimate off_face = shiftedStart(model, truth, i % 2 ? 1.5 : -1.5);
    const FitResult alone = fitter.fit(image, on_face);
    ASSERT_LT(pointRms(alone.landmarks, instanceLandmarks(model, truth)), 1.0);
    for (const bool face_first : {true, false}) {
      Fitter::FitChoice choice;
      const FitResult r = fitter.fitBest(
          image, face_first ? std::vector{on_face, off_face} : std::vector{off_face, on_face},
          &choice);
      const size_t face_index = face_first ? 0 : 1;
      EXPECT_EQ(choice.index, face_index);
      ASSERT_EQ(choice.shares.size(), 2u);
      std::printf("shares: face %.3f, background %.3f\n", choice.shares[face_index],
                  choice.shares[1 - face_index]);
      // Measured at the coarsest level: 0.15-0.29 on the face (its 9 appearance modes hold the
      // render's 13 only in part), 0.83-0.91 or a failed fit on the background.
      EXPECT_LT(choice.shares[face_index], 0.4);
      EXPECT_GT(choice.shares[1 - face_index], 2 * choice.shares[face_index]);
      // The chosen start's fit is fit()'s: the same levels from the same start.
      EXPECT_EQ(pointRms(r.landmarks, alone.landmarks), 0.0);
      EXPECT_EQ(r.level_iterations, alone.level_iterations);
      EXPECT_EQ(r.cost, alone.cost);
      ++trials;
    }
  }
  EXPECT_EQ(trials, 6);
}

TEST(FitterFitBest, OneStartIsTheFitAndNoStartAnError) {
  const Model& model = test::fitFixtureModel();
  Model one_level = model;
  one_level.coarse_levels.clear();
  std::mt19937 rng(43);
  const ModelInstance truth = test::randomInstance(model, rng);
  const cv::Mat image = test::renderForTest(model, truth, 9);
  const InitialEstimate start = shiftedStart(model, truth, 0.05);
  for (const Model* m : std::vector<const Model*>{&model, &one_level}) {
    const Fitter fitter(*m);
    Fitter::FitChoice choice;
    const FitResult a = fitter.fit(image, start);
    const FitResult b = fitter.fitBest(image, {start}, &choice);
    EXPECT_EQ(pointRms(a.landmarks, b.landmarks), 0.0);
    EXPECT_EQ(a.lambda, b.lambda);
    EXPECT_EQ(a.level_iterations, b.level_iterations);
    EXPECT_EQ(choice.index, 0u);
    ASSERT_EQ(choice.shares.size(), 1u);
    EXPECT_LT(choice.shares[0], 0.25);
    // A model without levels decides at its finest level: the off-face start loses there too.
    const FitResult c = fitter.fitBest(image, {shiftedStart(model, truth, 1.5), start}, &choice);
    EXPECT_EQ(choice.index, 1u);
    EXPECT_EQ(pointRms(a.landmarks, c.landmarks), 0.0);
    EXPECT_THROW(fitter.fitBest(image, {}, nullptr), Error);
  }
  EXPECT_EQ(levelCount(one_level), 1);
}

// A 2D AAM decides the same way (its own warp): SIC 2D from a start on the face and one off it.
TEST(FitterFitBest, ChoosesFor2dModelsToo) {
  const Model& m = test::model2d();
  Params params;
  params.algorithm = Algorithm::kSic2d;
  const Fitter fitter(m, params);
  const cv::Mat background = makeProceduralBackground(cv::Size(m.camera.width, m.camera.height), 5);
  const Eigen::VectorXd p = Eigen::VectorXd::Zero(m.pdm2d.modeCount());
  const Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m.appearance.modeCount() + 2);
  const Eigen::Vector4d q = test::centredSimilarity(m, 0.8, 4);
  const cv::Mat image = test::render2d(m, q, p, lambda, background);
  InitialEstimate on_face, off_face;
  on_face.similarity = test::centredSimilarity(m, 0.8, 4, Eigen::Vector2d(3, -2));
  off_face.similarity =
      test::centredSimilarity(m, 0.8, 4, Eigen::Vector2d(0.3 * m.camera.width, 0));
  Fitter::FitChoice choice;
  const FitResult r = fitter.fitBest(image, {off_face, on_face}, &choice);
  EXPECT_EQ(choice.index, 1u);
  ASSERT_EQ(choice.shares.size(), 2u);
  EXPECT_LT(choice.shares[1], 0.25);
  EXPECT_GT(choice.shares[0], 2 * choice.shares[1]);
  EXPECT_LT(pointRms(r.landmarks, shapeInstance2d(m.pdm2d, p, q)), 1.0);
}

// The restarts of a 2D AAM (nearby similarities): SIC 2D from starts 60 px off in six
// directions, every one's coarsest fit failed (share above kFailedFitShare) and restarted;
// measured 5 of 6 within 1 px against none without the restarts.
TEST(FitterFitBest, RestartsA2dFitToo) {
  const Model& m = test::model2d();
  ASSERT_GE(levelCount(m), 2);
  Params with;
  with.algorithm = Algorithm::kSic2d;
  with.prior_weight = 0;
  Params without = with;
  without.restart_failed_starts = false;
  const Fitter a(m, with), b(m, without);
  const cv::Mat background = makeProceduralBackground(cv::Size(m.camera.width, m.camera.height), 5);
  const Eigen::VectorXd p = Eigen::VectorXd::Zero(m.pdm2d.modeCount());
  const Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m.appearance.modeCount() + 2);
  const Eigen::Vector4d q = test::centredSimilarity(m, 0.8, 4);
  const cv::Mat image = test::render2d(m, q, p, lambda, background);
  const std::vector<Eigen::Vector2d> truth = shapeInstance2d(m.pdm2d, p, q);
  int with_ok = 0, without_ok = 0;
  for (int t = 0; t < 6; ++t) {
    InitialEstimate start;
    const Eigen::Vector2d off(60 * std::cos(t * M_PI / 6), 60 * std::sin(t * M_PI / 6));
    start.similarity = test::centredSimilarity(m, 0.8 * (t % 2 ? 1.1 : 0.9), 4, off);
    Fitter::FitChoice ca, cb;
    const FitResult ra = a.fitBest(image, {start}, &ca), rb = b.fitBest(image, {start}, &cb);
    EXPECT_GT(ca.shares[0], kFailedFitShare);
    EXPECT_EQ(ca.restarts, 7);
    EXPECT_EQ(cb.restarts, 0);
    with_ok += pointRms(ra.landmarks, truth) <= 1.0;
    without_ok += pointRms(rb.landmarks, truth) <= 1.0;
  }
  std::printf("2D starts 60 px off: %d/6 within 1 px with restarts, %d without\n", with_ok,
              without_ok);
  EXPECT_GE(with_ok, 3);
  EXPECT_GT(with_ok, without_ok);
}

// A detector that reports fixed candidates (and, through detect(), its detections).
class FixedCandidates : public FaceDetector {
 public:
  explicit FixedCandidates(std::vector<Candidate> candidates)
      : candidates_(std::move(candidates)) {}
  std::string name() const override { return "dlib"; }
  std::vector<cv::Rect> detect(const cv::Mat&, int) const override {
    std::vector<cv::Rect> boxes;
    for (const Candidate& c : candidates_)
      if (c.detected) boxes.push_back(c.box);
    return boxes;
  }
  std::vector<Candidate> candidates(const cv::Mat&, int max_count, int) const override {
    std::vector<Candidate> out = candidates_;
    out.resize(std::min<size_t>(out.size(), max_count));
    return out;
  }

 private:
  std::vector<Candidate> candidates_;
};

// Each box becomes the mean shape placed by the model's relation for the detector, with its box
// and verdict; a detector without scores lists its detections, all decided, at most max_count.
TEST(StartCandidates, EachBoxIsAStartWithItsBoxAndVerdict) {
  const Model& model = test::fitFixtureModel();
  const cv::Mat image(model.camera.height, model.camera.width, CV_8UC1, cv::Scalar(0));
  const cv::Rect a(300, 200, 280, 280), b(40, 60, 150, 150);
  const std::vector<StartCandidate> c =
      boxStartCandidates(model, FixedCandidates({{a, true}, {b, false}}), image);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(*c[0].box, a);
  EXPECT_TRUE(c[0].detected);
  EXPECT_EQ(*c[1].box, b);
  EXPECT_FALSE(c[1].detected);
  const InitialEstimate from_b = initialEstimateFromBox(model, b, boxRelationOf(model, "dlib"));
  EXPECT_EQ(c[1].start.pose.t, from_b.pose.t);
  EXPECT_EQ(c[1].start.pose.R, from_b.pose.R);
  EXPECT_TRUE(anyDetected(c));
  EXPECT_FALSE(anyDetected({c[1]}));
  EXPECT_EQ(boxStartCandidates(model, FixedCandidates({{a, true}, {b, false}}), image, 1).size(),
            1u);

  // The base class's candidates: the detections, largest first as detect() gives them.
  class Plain : public FaceDetector {
   public:
    std::string name() const override { return "haar"; }
    std::vector<cv::Rect> detect(const cv::Mat&, int) const override {
      return {cv::Rect(0, 0, 90, 90), cv::Rect(0, 0, 80, 80), cv::Rect(0, 0, 70, 70)};
    }
  };
  const std::vector<FaceDetector::Candidate> plain = Plain().candidates(image, 2);
  ASSERT_EQ(plain.size(), 2u);
  EXPECT_EQ(plain[1].box.width, 80);
  EXPECT_TRUE(plain[0].detected && plain[1].detected);
}

// The face taken from among a detection on the background and a near miss on the face; a near
// miss alone on the background is no face, on the face it is; a lone detection is fitted
// whatever it holds (the detector's decision, as before candidates).
TEST(StartCandidates, TheFitTakesTheFaceAndANearMissAloneMustExplainTheImage) {
  const Model& model = test::fitFixtureModel();
  const Fitter fitter(model);
  std::mt19937 rng(47);
  const ModelInstance truth = test::randomInstance(model, rng);
  const cv::Mat image = test::renderForTest(model, truth, 12);
  const StartCandidate face{shiftedStart(model, truth, 0.04), {}, false};
  const StartCandidate background{shiftedStart(model, truth, 1.5), {}, false};
  const FitResult alone = fitter.fit(image, face.start);

  StartCandidate detected_background = background;
  detected_background.detected = true;
  const std::optional<CandidateFit> both =
      fitCandidates(fitter, image, {detected_background, face});
  ASSERT_TRUE(both.has_value());
  EXPECT_EQ(both->index, 1u);
  EXPECT_EQ(pointRms(both->fit.landmarks, alone.landmarks), 0.0);

  const std::optional<CandidateFit> near_face = fitCandidates(fitter, image, {face});
  ASSERT_TRUE(near_face.has_value());
  EXPECT_EQ(pointRms(near_face->fit.landmarks, alone.landmarks), 0.0);
  EXPECT_FALSE(fitCandidates(fitter, image, {background}).has_value());
  const std::optional<CandidateFit> lone = fitCandidates(fitter, image, {detected_background});
  ASSERT_TRUE(lone.has_value());
  EXPECT_EQ(lone->index, 0u);
  EXPECT_FALSE(fitCandidates(fitter, image, {}).has_value());
}

// A detection whose fit explains the image as a face's does stands: the near misses are not
// fitted, even one that would explain more (here a start nearer the face than the detection's,
// with two iterations per level, so that the nearer start's first level ends nearer; in held-out
// AFW photographs, mostly another face or the background).
TEST(StartCandidates, ADetectionThatFitsAsAFaceStandsOverTheNearMisses) {
  const Model& model = test::fitFixtureModel();
  Params params;
  params.max_iterations = 2;
  const Fitter fitter(model, params);
  std::mt19937 rng(53);
  const ModelInstance truth = test::randomInstance(model, rng);
  const cv::Mat image = test::renderForTest(model, truth, 14);
  const StartCandidate detected{shiftedStart(model, truth, 0.08), {}, true};
  const StartCandidate nearer{shiftedStart(model, truth, 0.0), {}, false};
  Fitter::FitChoice choice;
  fitter.fitBest(image, {detected.start, nearer.start}, &choice);
  ASSERT_EQ(choice.shares.size(), 2u);
  std::printf("shares: detection %.3f, near miss %.3f\n", choice.shares[0], choice.shares[1]);
  ASSERT_LT(choice.shares[1], choice.shares[0]);  // by the share alone the near miss would win
  ASSERT_LE(choice.shares[0], kNearMissMaxShare);
  const std::optional<CandidateFit> f = fitCandidates(fitter, image, {nearer, detected});
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->index, 1u);
  EXPECT_EQ(pointRms(f->fit.landmarks, fitter.fit(image, detected.start).landmarks), 0.0);
}

}  // namespace
}  // namespace aam25d
