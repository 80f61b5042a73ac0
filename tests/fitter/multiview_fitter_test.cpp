// The multi-view fit (fitter/multiview_fitter.h): one view is the one-view fit; two calibrated
// views of a render of a known instance give its 3D shape in millimetres, absolutely, where one
// view cannot tell its size from its depth.
#include "fitter/multiview_fitter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "calib/calibration_io.h"
#include "common/error.h"
#include "common/pdm.h"
#include "common/warp.h"
#include "datasets/landmark_io.h"
#include "datasets/model_render.h"
#include "fit_fixture.h"
#include "fitter/camera_rescale.h"
#include "fitter/fitter.h"
#include "fitter/internal/appearance_policy.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/gradient_policy.h"
#include "fitter/internal/iteration_25d.h"
#include "fitter/internal/pose.h"
#include "fitter/internal/warp_evaluation.h"
#include "fitter/rig_start.h"
#include "fitter/size_mode.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

double shapeRmsMm(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  return std::sqrt((a - b).colwise().squaredNorm().mean());
}

Params finestParams(Algorithm algorithm) {
  Params params;
  params.algorithm = algorithm;
  params.coarse_to_fine = false;
  return params;
}

Rig fixtureRig() {
  return readRig(
      (fs::path(test::fitFixtureModelPath()).parent_path() / "cap" / "rig_truth.yml").string());
}

std::vector<RigView> rigViews(const Model& model, const Rig& rig) {
  std::vector<RigView> views = {RigView{model.camera, RigidTransform()}};
  for (size_t k = 1; k < rig.size(); ++k) views.push_back(RigView{rig.cameras[k], rig.poses[k]});
  return views;
}

class OneView : public ::testing::TestWithParam<Algorithm> {};

// With the model's own camera as its only view, the multi-view iteration is the one-view
// iteration with the appearance eliminated by its Schur complement instead of a joint solve:
// the same fit up to rounding.
TEST_P(OneView, IsTheOneViewFit) {
  const Model& model = test::fitFixtureModel();
  const Params params = finestParams(GetParam());
  const Fitter one(model, params);
  const MultiViewFitter multi(model, {RigView{model.camera, RigidTransform()}}, params);
  std::mt19937 rng(11);
  for (int i = 0; i < (test::quickMode() ? 1 : 2); ++i) {  // quick: the sanitizer run
    const ModelInstance truth = test::randomInstance(model, rng);
    const cv::Mat image = test::renderForTest(model, truth, 40 + i);
    const ModelInstance start = test::perturbed(model, truth, 1.0, rng);
    const InitialEstimate from{start.pose, start.p, {}};
    const FitResult a = one.fit(image, from);
    const MultiViewFitResult b = multi.fit({image}, from);
    EXPECT_EQ(a.status, b.fit.status);
    EXPECT_EQ(a.iterations, b.fit.iterations);
    EXPECT_LT(pointRms(a.landmarks, b.fit.landmarks), 1e-6);
    EXPECT_LT(pointRms(a.landmarks, b.view_landmarks[0]), 1e-6);
    EXPECT_NEAR(a.error, b.fit.error, 1e-6 * std::max(1.0, a.error));
    EXPECT_LT((a.lambda - b.view_lambda[0]).norm(), 1e-6 * std::max(1.0, a.lambda.norm()));
  }
}

INSTANTIATE_TEST_SUITE_P(Algorithms, OneView,
                         ::testing::Values(Algorithm::kEsfa, Algorithm::kSfa, Algorithm::kErsfa,
                                           Algorithm::kNfa),
                         [](const ::testing::TestParamInfo<Algorithm>& info) {
                           return algorithmName(info.param);
                         });

// The fixture's capture rig (its true calibration, two cameras): renders of one instance in both
// cameras, fitted from the paper's perturbed starts (eqs. 48-49, k = 1) by ESFA with both views
// and with camera 1's alone. The 3D shape in camera 1's frame against the truth, nothing aligned
// (eq. 50 without its alignment): the absolute error, size and depth included.
TEST(MultiView, TwoCalibratedViewsGiveTheAbsoluteShape) {
  const Model& model = test::fitFixtureModel();
  const fs::path rig_file =
      fs::path(test::fitFixtureModelPath()).parent_path() / "cap" / "rig_truth.yml";
  const Rig rig = readRig(rig_file.string());
  ASSERT_GE(rig.size(), 2u);
  const Params params = finestParams(Algorithm::kEsfa);
  const MultiViewFitter multi(
      model, {RigView{model.camera, RigidTransform()}, RigView{rig.cameras[1], rig.poses[1]}},
      params);
  const Fitter one(model, params);
  const Model second = withView(model, rig.cameras[1], rig.poses[1]);
  std::mt19937 rng(17);
  std::vector<double> multi_mm, single_mm, multi_px;
  // Converged as experiment 1 counts it: camera 1's landmarks within 1 px of the truth.
  int trials = 0, converged = 0, multi_within = 0, single_within = 0;
  // All 8 renders in quick mode too: with 3 (6 trials) one view's median depth error came within
  // a factor 2 of the rig's by chance (0.325 against 0.169 mm; 8 renders: 0.650 against 0.158).
  for (int i = 0; i < 8; ++i) {
    const ModelInstance truth = test::randomInstance(model, rng);
    ModelInstance seen = truth;
    seen.pose = rig.poses[1] * truth.pose;
    const std::vector<cv::Mat> images = {test::renderForTest(model, truth, 70 + i),
                                         test::renderForTest(second, seen, 90 + i)};
    const Eigen::Matrix3Xd true_shape = describeFit(model, truth.p, truth.pose).shape_camera;
    const std::vector<Eigen::Vector2d> true_2d = instanceLandmarks(second, seen);
    const std::vector<Eigen::Vector2d> true_2d_camera1 = instanceLandmarks(model, truth);
    for (int j = 0; j < 2; ++j) {
      const ModelInstance start = test::perturbed(model, truth, 1.0, rng);
      const InitialEstimate from{start.pose, start.p, {}};
      const MultiViewFitResult r = multi.fit(images, from);
      const FitResult s = one.fit(images[0], from);
      ++trials;
      converged += r.fit.status != FitStatus::kDiverged;
      multi_mm.push_back(shapeRmsMm(r.fit.shape_camera, true_shape));
      single_mm.push_back(shapeRmsMm(s.shape_camera, true_shape));
      multi_px.push_back(pointRms(r.view_landmarks[1], true_2d));
      multi_within += pointRms(r.fit.landmarks, true_2d_camera1) < 1.0;
      single_within += pointRms(s.landmarks, true_2d_camera1) < 1.0;
    }
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::printf(
      "%d trials, %d not diverged; within 1 px in camera 1: two views %d, camera 1 alone %d; "
      "absolute 3D shape RMS median: two views %.3f mm, camera 1 alone %.3f mm; view 2's "
      "landmarks median %.3f px from the truth\n",
      trials, converged, multi_within, single_within, median(multi_mm), median(single_mm),
      median(multi_px));
  EXPECT_GE(multi_within, single_within);
  EXPECT_LT(median(multi_mm), 1.0);
  EXPECT_LT(median(multi_px), 1.0);
  EXPECT_GT(median(single_mm), 2 * median(multi_mm));
}

// A face 8 % larger than the model's mean (the size mode, fitter/size_mode.h, at 1.6 of its
// standard deviations; the other modes random) in two views: the fit measures its size, where
// camera 1 alone, whose model has no size to fit, puts it as much farther away.
TEST(MultiView, MeasuresTheFaceSize) {
  const Model& model = test::fitFixtureModel();
  const Rig rig = fixtureRig();
  const Params params = finestParams(Algorithm::kEsfa);
  const MultiViewFitter multi(model, rigViews(model, rig), params);
  ASSERT_TRUE(multi.fitsSize());
  const Model& sized = multi.viewModel(0);
  const int n = sized.shapeModeCount();
  ASSERT_EQ(n, model.shapeModeCount() + 1);
  const Fitter one(model, params);
  std::mt19937 rng(41);
  std::vector<double> ratio_error, multi_mm, single_mm;
  for (int i = 0; i < (test::quickMode() ? 2 : 5); ++i) {
    ModelInstance truth = test::randomInstance(model, rng);
    truth.p.conservativeResize(n);
    truth.p[n - 1] = 1.6 * std::sqrt(sized.pdm.variances[n - 1]);
    const double true_ratio = sizeRatio(sized.pdm, truth.p);
    std::vector<cv::Mat> images;
    for (int k = 0; k < multi.viewCount(); ++k) {
      ModelInstance seen = truth;
      seen.pose = rig.poses[k] * truth.pose;
      images.push_back(test::renderForTest(multi.viewModel(k), seen, 50 + 2 * i + k));
    }
    const Eigen::Matrix3Xd true_shape = describeFit(sized, truth.p, truth.pose).shape_camera;
    // The truth's pose and proportions at the mean size, as a one-view fit would start it.
    const InitialEstimate from{truth.pose, truth.p.head(n - 1), {}};
    const MultiViewFitResult r = multi.fit(images, from);
    const FitResult s = one.fit(images[0], from);
    ratio_error.push_back(std::abs(r.size_ratio - true_ratio));
    multi_mm.push_back(shapeRmsMm(r.fit.shape_camera, true_shape));
    single_mm.push_back(shapeRmsMm(s.shape_camera, true_shape));
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::printf(
      "a face 8 %% larger: size ratio off by %.4f (median), absolute 3D RMS two views "
      "%.2f mm, camera 1 alone %.2f mm\n",
      median(ratio_error), median(multi_mm), median(single_mm));
  EXPECT_LT(median(ratio_error), 0.01);
  EXPECT_LT(median(multi_mm), 1.0);
  EXPECT_GT(median(single_mm), 5 * median(multi_mm));
}

// The normal equations the multi-view iteration sums, H = sum_k J_k^T J_k and b = sum_k J_k^T
// E_k over the views k (SFA's: the image gradient, lambda at zero), from each view's analytic
// steepest-descent images (shapePoseSystem through the view's camera, distortion and pose in
// camera 1's frame) against the same sums from central differences of each view's warped image
// with respect to the shared parameters: p and the pose offset in camera 1's frame, folded as
// the fitter folds it. The images are smoothed so that the differences measure the
// derivative, not the bilinear interpolation's kinks. Each entry is compared after scaling by
// the differences' diagonal (H_ij / sqrt(H_ii H_jj)), so that millimetres, radians and mode
// units weigh alike.
TEST(MultiView, NormalEquationsMatchFiniteDifferences) {
  const Model& model = test::fitFixtureModel();
  const Rig rig = readRig(
      (fs::path(test::fitFixtureModelPath()).parent_path() / "cap" / "rig_truth.yml").string());
  ASSERT_GE(rig.size(), 2u);
  ASSERT_GT(rig.cameras[1].D.norm(), 0) << "the test wants a distorted second camera";
  const MultiViewFitter multi(
      model, {RigView{model.camera, RigidTransform()}, RigView{rig.cameras[1], rig.poses[1]}},
      finestParams(Algorithm::kSfa));
  std::mt19937 rng(5);
  const ModelInstance truth = test::randomInstance(model, rng, 0.5, 0.5, 12);
  Params params = finestParams(Algorithm::kSfa);
  params.prior_weight = 0;
  FitState st;
  const int n = multi.viewModel(0).shapeModeCount(), P = n + 6;  // the size mode last
  st.p = Eigen::VectorXd::Zero(n);
  st.p.head(model.shapeModeCount()) = test::perturbed(model, truth, 0.3, rng).p;
  st.p[n - 1] = 0.5 * std::sqrt(multi.viewModel(0).pdm.variances[n - 1]);
  st.offset = model.base_pose.inverse() * truth.pose;

  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(P, P), H_fd = H;
  Eigen::VectorXd b = Eigen::VectorXd::Zero(P), b_fd = b;
  for (int k = 0; k < 2; ++k) {
    const FitModel fm(multi.viewModel(k));
    ModelInstance seen = truth;
    seen.pose = rig.poses[k] * truth.pose;
    cv::Mat features;
    const Model plain = withView(model, rig.cameras[k], rig.poses[k]);  // the truth's 4 modes
    cv::GaussianBlur(toGreyFloat(test::renderForTest(plain, seen, 30 + k)), features, cv::Size(),
                     3.0);
    st.lambda = Eigen::VectorXd::Zero(fm.appearanceCount());
    const WarpEvaluation ev = evaluateWarp25d(fm, features, st, 1.0);
    ASSERT_TRUE(ev.failure.empty()) << "view " << k + 1 << ": " << ev.failure;
    const ParameterPrior none;
    const auto appearance = makeAppearancePolicy(fm, params, nullptr, none);
    const auto gradient_policy = makeGradientPolicy(fm, params, features);
    ErrorImage error;
    FitState s = st;
    ASSERT_EQ(appearance->formErrorImage(ev, &s, &error), "");
    const ShapePoseSystem sys = shapePoseSystem(
        fm, st.p, ev, gradient_policy->compute(ev, appearance->gradientTexture(error)), error, 1);
    H += sys.H;
    b += sys.b;

    // J's column j: d I(W(x; p, q)) / d theta_j, shape modes moved by a hundredth of their sd,
    // the rotation by 1e-4 rad, the translation by 0.01 mm.
    Eigen::MatrixXd J(fm.pixelCount(), P);
    for (int j = 0; j < P; ++j) {
      const double h = j < n       ? 0.01 * std::sqrt(fm.model().pdm.variances[j])
                       : j < n + 3 ? 1e-4
                                   : 1e-2;
      auto warped = [&](double step) {
        FitState moved = st;
        if (j < n) {
          moved.p[j] += step;
        } else {
          Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero();
          q[j - n] = step;
          moved.offset = foldIncrement(st.offset, q);
        }
        const WarpEvaluation e = evaluateWarp25d(fm, features, moved, 1.0);
        EXPECT_TRUE(e.failure.empty()) << e.failure;
        return Eigen::VectorXd(e.warped.cast<double>());
      };
      J.col(j) = (warped(h) - warped(-h)) / (2 * h);
    }
    H_fd += J.transpose() * J;
    b_fd += J.transpose() * error.error.cast<double>();
  }
  const Eigen::VectorXd scale = H_fd.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd Hn = scale.asDiagonal() * H * scale.asDiagonal();
  const Eigen::MatrixXd Hn_fd = scale.asDiagonal() * H_fd * scale.asDiagonal();
  const Eigen::VectorXd bn = scale.asDiagonal() * b, bn_fd = scale.asDiagonal() * b_fd;
  const double max_h = (Hn - Hn_fd).cwiseAbs().maxCoeff();
  const double rel_b = (bn - bn_fd).norm() / bn_fd.norm();
  std::printf(
      "%d parameters: max |H_ij - H_fd_ij| / sqrt(H_fd_ii H_fd_jj) = %.4f, "
      "|b - b_fd| / |b_fd| = %.4f (diagonally scaled)\n",
      P, max_h, rel_b);
  EXPECT_LT(max_h, 0.05);
  EXPECT_LT(rel_b, 0.05);
}

// A view without an image is left out: the fit of camera 2's image alone, in a two-view
// fitter, is the one-view fit through camera 2 (its model as withView makes it), the start and
// the result carried between the frames by the rig.
TEST(MultiView, AViewWithoutAnImageIsLeftOut) {
  const Model& model = test::fitFixtureModel();
  const Rig rig = fixtureRig();
  const std::vector<RigView> views = rigViews(model, rig);
  const Params params = finestParams(Algorithm::kEsfa);
  // Without the size mode, which one view cannot measure (its prior would hold it).
  const MultiViewFitter multi(model, {views[0], views[1]}, params, 0.0);
  const Fitter second(multi.viewModel(1), params);
  std::mt19937 rng(23);
  const ModelInstance truth = test::randomInstance(model, rng);
  ModelInstance seen = truth;
  seen.pose = rig.poses[1] * truth.pose;
  const cv::Mat image = test::renderForTest(multi.viewModel(1), seen, 12);
  const ModelInstance start = test::perturbed(model, truth, 1.0, rng);
  const InitialEstimate from{start.pose, start.p, {}};
  const MultiViewFitResult r = multi.fit({cv::Mat(), image}, from);
  const FitResult one = second.fit(image, InitialEstimate{rig.poses[1] * start.pose, start.p, {}});
  EXPECT_EQ(r.fit.iterations, one.iterations);
  EXPECT_LT(pointRms(r.view_landmarks[1], one.landmarks), 1e-6);
  EXPECT_TRUE(std::isnan(r.view_error[0]));
  EXPECT_EQ(r.view_lambda[0].size(), 0);
  EXPECT_NEAR(r.view_error[1], one.error, 1e-6 * std::max(1.0, one.error));
  // Camera 1's landmarks: where the fitted face projects in camera 1.
  EXPECT_LT(pointRms(r.fit.landmarks, r.view_landmarks[0]), 1e-9);
  const RigidTransform back = rig.poses[1].inverse() * one.head_pose.pdm_to_camera;
  EXPECT_LT((back.t - r.fit.head_pose.pdm_to_camera.t).norm(), 1e-6);
  EXPECT_THROW(multi.fit({cv::Mat(), cv::Mat()}, from), Error);
}

// The start from the views' landmarks: the true landmarks of a known instance in two views
// triangulate to its 3D landmarks, and the PDM placed on them is the instance up to the shape
// modes' shrinkage; a start carried from camera 2 into camera 1 projects where it did.
TEST(RigStart, TriangulatedLandmarksPlaceTheModel) {
  const Model& model = test::fitFixtureModel();
  const Rig rig = fixtureRig();
  const std::vector<RigView> views = rigViews(model, rig);
  const MultiViewFitter multi(model, views);
  std::mt19937 rng(31);
  std::vector<double> mm;
  for (int i = 0; i < 5; ++i) {
    const ModelInstance truth = test::randomInstance(model, rng, 0.5, 0.5, 10.0 * (i - 2));
    std::vector<std::vector<Eigen::Vector2d>> landmarks;
    for (size_t k = 0; k < views.size(); ++k) {
      ModelInstance seen = truth;
      seen.pose = views[k].camera1_to_view * truth.pose;
      landmarks.push_back(
          instanceLandmarks(withView(model, views[k].camera, views[k].camera1_to_view), seen));
    }
    const InitialEstimate start = startFromViewLandmarks(multi.viewModel(0), views, landmarks);
    mm.push_back(shapeRmsMm(describeFit(multi.viewModel(0), start.p, start.pose).shape_camera,
                            describeFit(model, truth.p, truth.pose).shape_camera));
    // One view's landmarks are not enough.
    std::vector<std::vector<Eigen::Vector2d>> one = landmarks;
    for (size_t k = 1; k < one.size(); ++k) one[k].clear();
    EXPECT_THROW(startFromViewLandmarks(multi.viewModel(0), views, one), Error);
  }
  std::sort(mm.begin(), mm.end());
  std::printf("start from two views' true landmarks: 3D shape RMS median %.3f mm, worst %.3f mm\n",
              mm[mm.size() / 2], mm.back());
  EXPECT_LT(mm.back(), 1.0);

  // A start moved to 110 % of its distance and grown as much: camera 1 sees nearly the same.
  {
    const ModelInstance t = test::randomInstance(model, rng);
    const Model& sized = multi.viewModel(0);
    const InitialEstimate near{t.pose, t.p, {}};
    const InitialEstimate far = startAtDepth(sized, near, 1.1);
    const FitResult a = describeFit(sized, startAtDepth(sized, near, 1.0).p, near.pose);
    const FitResult b = describeFit(sized, far.p, far.pose);
    EXPECT_NEAR(sizeRatio(sized.pdm, far.p) / sizeRatio(sized.pdm, a.p), 1.1, 0.002);
    EXPECT_NEAR(b.shape_camera.rowwise().mean().norm() / a.shape_camera.rowwise().mean().norm(),
                1.1, 1e-6);
    EXPECT_LT(pointRms(a.landmarks, b.landmarks), 0.5);
    std::printf("at 110 %% of the distance: camera 1's landmarks move %.3f px\n",
                pointRms(a.landmarks, b.landmarks));
  }

  const ModelInstance truth = test::randomInstance(model, rng);
  const InitialEstimate in_view2{rig.poses[1] * truth.pose, truth.p, {}};
  const InitialEstimate in_camera1 = startInCamera1(in_view2, views[1]);
  EXPECT_LT((in_camera1.pose.t - truth.pose.t).norm(), 1e-9);
  EXPECT_LT((in_camera1.pose.R - truth.pose.R).norm(), 1e-12);
}

// The rig's conventions against aam25d-synth's independent truth: its true 3D landmarks in
// camera 1's frame, seen through camera 2 at its rig pose, land on its true camera-2 landmarks;
// the true landmark files of both views triangulate onto its 3D landmarks.
TEST(RigStart, AgreesWithTheCaptureGenerator) {
  const Model& model = test::fitFixtureModel();
  const fs::path cap = fs::path(test::fitFixtureModelPath()).parent_path() / "cap";
  const Rig rig = fixtureRig();
  const std::vector<RigView> views = rigViews(model, rig);
  std::ifstream in(cap / "truth.json");
  const nlohmann::json truth = nlohmann::json::parse(in);
  std::vector<double> reprojection_px, start_mm;
  for (const nlohmann::json& face : truth.at("faces")) {
    Points3 X(3, 68);
    for (int i = 0; i < 68; ++i)
      for (int a = 0; a < 3; ++a) X(a, i) = face.at("landmarks3d_cam1").at(i).at(a).get<double>();
    const std::vector<Eigen::Vector2d> seen = projectPoints(rig.cameras[1], rig.poses[1], X);
    for (int i = 0; i < 68; ++i) {
      const Eigen::Vector2d t(face.at("landmarks2d").at(1).at(i).at(0).get<double>(),
                              face.at("landmarks2d").at(1).at(i).at(1).get<double>());
      reprojection_px.push_back((seen[i] - t).norm());
    }
    std::vector<std::vector<Eigen::Vector2d>> landmarks;
    for (const char* cam : {"cam1", "cam2"})
      landmarks.push_back(
          readLandmarks(
              (cap / "faces" / cam / (face.at("name").get<std::string>() + ".pts")).string(), 68)
              .points);
    std::vector<bool> both = {true, true};
    double sum = 0;
    for (int i = 0; i < 68; ++i)
      sum += (triangulateInRig(views, {landmarks[0][i], landmarks[1][i]}, both) - X.col(i))
                 .squaredNorm();
    start_mm.push_back(std::sqrt(sum / 68));
  }
  std::sort(reprojection_px.begin(), reprojection_px.end());
  std::sort(start_mm.begin(), start_mm.end());
  std::printf(
      "camera 2: true 3D landmarks reproject %.2g px (worst) from the true 2D ones; the "
      "landmark files triangulate %.2f mm RMS (median) from the true 3D landmarks\n",
      reprojection_px.back(), start_mm[start_mm.size() / 2]);
  EXPECT_LT(reprojection_px.back(), 1e-3);
  EXPECT_LT(start_mm[start_mm.size() / 2], 2.0);
}

TEST(MultiView, RefusesWhatItCannotFit) {
  const Model& model = test::fitFixtureModel();
  RigidTransform moved;
  moved.t = Eigen::Vector3d(100, 0, 0);
  EXPECT_THROW(MultiViewFitter(model, {}), Error);
  EXPECT_THROW(MultiViewFitter(model, {RigView{model.camera, moved}}), Error);
  const MultiViewFitter two(
      model, {RigView{model.camera, RigidTransform()}, RigView{model.camera, moved}});
  const cv::Mat image(model.camera.height, model.camera.width, CV_8UC1, cv::Scalar(100));
  EXPECT_THROW(two.fit({image}, InitialEstimate::fromPose(model.base_pose)), Error);
  EXPECT_THROW(
      two.fit({image, cv::Mat(10, 10, CV_8UC1)}, InitialEstimate::fromPose(model.base_pose)),
      Error);
}

}  // namespace
}  // namespace aam25d
