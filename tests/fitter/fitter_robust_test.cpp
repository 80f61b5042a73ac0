// The robust algorithms (section 3.4) on renders with a covered quarter of the face, and the
// pose recovery over large head rotations tracked frame by frame (section 6.3, figure 11).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <random>

#include "common/statistics.h"
#include "fit_fixture.h"
#include "fitter/fitter.h"
#include "fitter/internal/pose.h"
#include "test_data.h"

namespace aam25d {
namespace {

// Covers the quarter of the face's landmark box that holds its lower-right corner with an
// unrelated texture (another procedural background).
cv::Mat occludeQuarter(const cv::Mat& image, const std::vector<Eigen::Vector2d>& landmarks,
                       unsigned seed) {
  Eigen::Vector2d lo = landmarks[0], hi = landmarks[0];
  for (const auto& p : landmarks) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector2d mid = 0.5 * (lo + hi);
  const cv::Rect quarter(cv::Point(int(mid.x()), int(mid.y())),
                         cv::Point(int(hi.x()), int(hi.y())));
  const cv::Mat other = makeProceduralBackground(image.size(), seed + 999);
  cv::Mat out = image.clone();
  cv::Mat patch = other(quarter).clone();
  // High-contrast stripes so that the cover does not look like skin.
  for (int y = 0; y < patch.rows; ++y)
    for (int x = 0; x < patch.cols; ++x)
      if (((x / 6) + (y / 6)) % 2) patch.at<cv::Vec3b>(y, x) = cv::Vec3b(20, 20, 20);
  patch.copyTo(out(quarter));
  return out;
}

struct OcclusionCounts {
  int trials = 0, plain_ok = 0, robust_ok = 0, robust_only = 0;
  int robust_closer = 0;  // trials where the robust fit ends nearer the truth
  double plain_median_px = 0, robust_median_px = 0;
};

// Renders of known instances with a covered quarter, each fitted from one perturbed start by
// `plain` and by its robust counterpart `robust` (the robust scale from the training fits' MAD,
// section 3.4.1: a quarter of the face is more than a fixed 10 % outlier fraction rejects).
OcclusionCounts occlusionTrials(Algorithm plain_algorithm, Algorithm robust_algorithm,
                                int full_trials, unsigned seed) {
  const Model& model = test::fitFixtureModel();
  Params plain, robust;
  plain.algorithm = plain_algorithm;
  robust.algorithm = robust_algorithm;
  robust.robust_scale = RobustScale::kModelMad;
  plain.max_iterations = robust.max_iterations = 30;
  const Fitter plain_fitter(model, plain), robust_fitter(model, robust);
  std::mt19937 rng(seed);
  OcclusionCounts c;
  std::vector<double> plain_rms, robust_rms;
  c.trials = test::quickMode() ? std::max(6, full_trials / 4) : full_trials;  // quick: sanitizer
  for (int t = 0; t < c.trials; ++t) {
    const ModelInstance truth = test::randomInstance(model, rng);
    const std::vector<Eigen::Vector2d> truth_2d = instanceLandmarks(model, truth);
    const cv::Mat image = occludeQuarter(test::renderForTest(model, truth, 500 + t), truth_2d, t);
    const ModelInstance start = test::perturbed(model, truth, 1.0, rng);
    const InitialEstimate init{start.pose, start.p, start.lambda};
    const double rms_a = pointRms(plain_fitter.fit(image, init).landmarks, truth_2d);
    const double rms_b = pointRms(robust_fitter.fit(image, init).landmarks, truth_2d);
    if (t < 5)
      std::printf("trial %d: %s %.2f px, %s %.2f px\n", t, algorithmName(plain_algorithm).c_str(),
                  rms_a, algorithmName(robust_algorithm).c_str(), rms_b);
    const bool a = rms_a <= 1.0, b = rms_b <= 1.0;
    c.plain_ok += a;
    c.robust_ok += b;
    c.robust_only += b && !a;
    c.robust_closer += rms_b < rms_a;
    plain_rms.push_back(rms_a);
    robust_rms.push_back(rms_b);
  }
  c.plain_median_px = median(plain_rms);
  c.robust_median_px = median(robust_rms);
  const std::string p = algorithmName(plain_algorithm), r = algorithmName(robust_algorithm);
  std::printf("occluded quarter: %s %d/%d, %s %d/%d within 1 px; %s only: %d\n", p.c_str(),
              c.plain_ok, c.trials, r.c_str(), c.robust_ok, c.trials, r.c_str(), c.robust_only);
  std::printf("  median RMS %s %.2f px, %s %.2f px; %s nearer the truth in %d/%d\n", p.c_str(),
              c.plain_median_px, r.c_str(), c.robust_median_px, r.c_str(), c.robust_closer,
              c.trials);
  return c;
}

TEST(FitterRobust, ErsfaConvergesUnderOcclusionWhereEsfaDoesNot) {
  const OcclusionCounts c = occlusionTrials(Algorithm::kEsfa, Algorithm::kErsfa, 50, 41);
  EXPECT_GT(c.robust_only, c.trials / 2);
}

// The exact robust algorithms take the input image's gradient, and the stripes' strong edges
// keep pulling wherever a covered pixel's error stays under its threshold: they do not converge
// under this cover (as in experiment 3, docs/results/exp3-robustness.md, where RSFA and RNFA
// track only a few degrees with the block), but they end nearer the truth than their
// least-squares counterparts in most trials (18/24 and 19/24 here).
TEST(FitterRobust, RsfaEndsNearerTheTruthUnderOcclusionThanSfa) {
  const OcclusionCounts c = occlusionTrials(Algorithm::kSfa, Algorithm::kRsfa, 24, 42);
  EXPECT_GE(3 * c.robust_closer, 2 * c.trials);
  EXPECT_LT(c.robust_median_px, c.plain_median_px);
}

TEST(FitterRobust, RnfaEndsNearerTheTruthUnderOcclusionThanNfa) {
  const OcclusionCounts c = occlusionTrials(Algorithm::kNfa, Algorithm::kRnfa, 24, 43);
  EXPECT_GE(3 * c.robust_closer, 2 * c.trials);
  EXPECT_LT(c.robust_median_px, c.plain_median_px);
}

TEST(FitterRobust, ErnfaConvergesUnderOcclusionWhereEnfaDoesNot) {
  const OcclusionCounts c = occlusionTrials(Algorithm::kEnfa, Algorithm::kErnfa, 24, 44);
  EXPECT_GT(c.robust_only, c.trials / 2);
}

// A head turning in yaw by 1-degree steps from facing the camera to +75, -75 and back, each
// frame fitted from the previous frame's result (section 6.3): ERSFA with the MAD scale,
// back-face culling and the depth test stays under 3 px, and the pose follows the truth without
// drifting.
TEST(FitterRobust, YawSweepTrackedFrameByFrame) {
  const Model& model = test::fitFixtureModel();
  Params params;
  params.algorithm = Algorithm::kErsfa;
  params.robust_scale = RobustScale::kModelMad;
  params.max_iterations = 20;
  const Fitter fitter(model, params);
  std::mt19937 rng(7);
  ModelInstance truth = test::randomInstance(model, rng, 0.5, 0.5, 0);
  // Angles count from a face looking straight at the camera (PDM axes along the camera's),
  // not from the base pose, which holds the training captures' mean head turn.
  const HeadPose base = headPoseOf(model.base_pose);
  std::printf("base pose: yaw %.1f, pitch %.1f, roll %.1f deg\n", base.yaw, base.pitch, base.roll);
  truth.pose.R.setIdentity();
  const ModelInstance frontal = truth;
  InitialEstimate current{frontal.pose, truth.p, truth.lambda};
  double worst_rms = 0, worst_angle = 0, worst_yaw_error = 0;
  double last_rotation_error = 0, last_translation_error = 0;
  // Quick mode (the sanitizer run): 3-degree steps to +-45 degrees, 60 frames instead of 300.
  const int step = test::quickMode() ? 3 : 1, turn = test::quickMode() ? 45 : 75;
  std::vector<int> sweep;
  for (int a = 0; a <= turn; a += step) sweep.push_back(a);
  for (int a = turn - step; a >= -turn; a -= step) sweep.push_back(a);
  for (int a = -turn + step; a <= 0; a += step) sweep.push_back(a);
  for (size_t f = 0; f < sweep.size(); ++f) {
    const int angle = sweep[f];
    truth.pose = frontal.pose *
                 RigidTransform{rotationFromVector(Eigen::Vector3d(0, angle * M_PI / 180.0, 0)),
                                Eigen::Vector3d::Zero()};
    const cv::Mat image = test::renderForTest(model, truth, 1000 + f);
    const FitResult r = fitter.fit(image, current);
    const double rms = pointRms(r.landmarks, instanceLandmarks(model, truth));
    const double yaw_error =
        rotationVector(r.head_pose.pdm_to_camera.R * truth.pose.R.transpose()).norm() * 180 / M_PI;
    if (rms > worst_rms) {
      worst_rms = rms;
      worst_angle = angle;
    }
    worst_yaw_error = std::max(worst_yaw_error, yaw_error);
    current = InitialEstimate{r.head_pose.pdm_to_camera, r.p, r.lambda};
    last_rotation_error = yaw_error;
    last_translation_error = (r.head_pose.pdm_to_camera.t - truth.pose.t).norm();
  }
  std::printf(
      "yaw sweep 0 -> %d -> -%d -> 0 (%zu frames): worst RMS %.2f px at %.0f deg, worst "
      "rotation error %.2f deg\n",
      turn, turn, sweep.size(), worst_rms, worst_angle, worst_yaw_error);
  std::printf("back at 0 deg: rotation error %.2f deg, translation error %.2f mm\n",
              last_rotation_error, last_translation_error);
  EXPECT_LT(worst_rms, 3.0);
  EXPECT_LT(worst_yaw_error, 5.0);
  // No drift: after 300 frames the pose is as good as at the start.
  EXPECT_LT(last_rotation_error, 1.0);
  EXPECT_LT(last_translation_error, 5.0);
}

// The pose offset s_psi accumulates increments over a whole +-90 degree turn in the image plane
// (roll, 2-degree steps, each frame from the previous fit): the eq. 6 basis is re-evaluated at
// the updated mesh every iteration, so the pose is recovered at every angle and nothing drifts.
// (With the paper's base-pose form of the efficient gradient, EfficientGradient::kBasePose,
// ESFA loses the face in this sweep, 884 px off at worst: the frame's x and y no longer point
// along the image's.)
TEST(FitterPose, RollSweepToNinetyDegreesWithoutDrift) {
  const Model& model = test::fitFixtureModel();
  Params params;
  params.algorithm = Algorithm::kEsfa;
  params.max_iterations = 20;
  const Fitter fitter(model, params);
  std::mt19937 rng(9);
  ModelInstance truth = test::randomInstance(model, rng, 0.5, 0.5, 0);
  const RigidTransform start_pose = truth.pose;
  InitialEstimate current{truth.pose, truth.p, truth.lambda};
  // Quick mode (the sanitizer run): 6-degree steps, 60 frames instead of 180.
  const int step = test::quickMode() ? 6 : 2;
  std::vector<int> sweep;
  for (int a = 0; a <= 90; a += step) sweep.push_back(a);
  for (int a = 90 - step; a >= -90; a -= step) sweep.push_back(a);
  for (int a = -90 + step; a <= 0; a += step) sweep.push_back(a);
  double worst_rms = 0, worst_rotation = 0, last_rotation = 0;
  for (size_t f = 0; f < sweep.size(); ++f) {
    truth.pose = start_pose *
                 RigidTransform{rotationFromVector(Eigen::Vector3d(0, 0, sweep[f] * M_PI / 180.0)),
                                Eigen::Vector3d::Zero()};
    const FitResult r = fitter.fit(test::renderForTest(model, truth, 3000 + f), current);
    worst_rms = std::max(worst_rms, pointRms(r.landmarks, instanceLandmarks(model, truth)));
    last_rotation =
        rotationVector(r.head_pose.pdm_to_camera.R * truth.pose.R.transpose()).norm() * 180 / M_PI;
    worst_rotation = std::max(worst_rotation, last_rotation);
    current = InitialEstimate{r.head_pose.pdm_to_camera, r.p, r.lambda};
  }
  std::printf(
      "roll sweep 0 -> 90 -> -90 -> 0 (%zu frames): worst RMS %.2f px, worst rotation "
      "error %.2f deg, at the end %.2f deg\n",
      sweep.size(), worst_rms, worst_rotation, last_rotation);
  EXPECT_LT(worst_rms, 2.5);
  EXPECT_LT(worst_rotation, 1.5);
  EXPECT_LT(last_rotation, 0.5);
}

}  // namespace
}  // namespace aam25d
