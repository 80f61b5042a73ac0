#include "builder/photo_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "builder/pdm_landmark_fit.h"
#include "builder/photograph_textures.h"
#include "common/contour_slide.h"
#include "common/error.h"
#include "common/pdm.h"
#include "datasets/landmark_io.h"
#include "fitter/fitter_cache.h"
#include "random_pdm_fixture.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

struct Photograph {
  Camera camera;
  RigidTransform pose;
  Eigen::VectorXd p;
  Landmarks2D landmarks;
};

// A photograph of a random instance through a pinhole of `focal` at `distance` mm, turned by
// `yaw_deg` about the vertical axis: its exact landmarks.
Photograph photograph(const ShapeModel& pdm, std::mt19937& rng, int width, int height, double focal,
                      double distance, double yaw_deg) {
  std::normal_distribution<double> g(0, 1);
  Photograph ph;
  ph.camera = focalCamera(focal, width, height);
  ph.p.resize(pdm.modeCount());
  for (int j = 0; j < ph.p.size(); ++j) ph.p[j] = 0.8 * g(rng) * std::sqrt(pdm.variances[j]);
  ph.pose.R = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() *
              Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).toRotationMatrix();
  ph.pose.t = Eigen::Vector3d(15, -10, distance);
  ph.landmarks.points = projectPoints(ph.camera, ph.pose, shapeInstance(pdm, ph.p));
  ph.landmarks.source = "photo.pts";
  return ph;
}

double rotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() * 180 / M_PI;
}

// Renders of known cameras (fields of view 30 to 75 degrees, faces at 35-50 cm, turned up to 40
// degrees): the unknown-focal fit recovers the focal length within 10 % and the pose within 2
// degrees, starting from the prior's 60 degrees every time.
TEST(PhotoFit, RecoversTheFocalLengthAndThePoseOfKnownCameras) {
  std::mt19937 rng(7);
  const ShapeModel pdm = test::randomPdm(rng, 60, 8);
  PhotoFitOptions options;
  options.fit.prior_weight = 0.25;  // landmarks good to half a pixel
  int cases = 0;
  for (const double fov : {30.0, 45.0, 60.0, 75.0}) {
    for (const double yaw : {0.0, 25.0, -40.0}) {
      const int width = 800, height = 600;
      const double focal = 0.5 * width / std::tan(0.5 * fov * M_PI / 180);
      // The face fills about a third of the image's width.
      const double distance = focal * 150 / (width / 3.0);
      const Photograph ph = photograph(pdm, rng, width, height, focal, distance, yaw);
      const PhotoFit fit = fitPdmToPhotograph(pdm, width, height, ph.landmarks, options);
      EXPECT_NEAR(fit.camera.K(0, 0) / focal, 1.0, 0.10) << "fov " << fov << " yaw " << yaw;
      EXPECT_LT(rotationAngleDeg(fit.fit.pose.R, ph.pose.R), 2.0)
          << "fov " << fov << " yaw " << yaw;
      EXPECT_LT(fit.fit.rms_px, 0.5);
      EXPECT_FALSE(implausiblePhotoFit(pdm, fit, ph.landmarks, options).has_value());
      ++cases;
    }
  }
  EXPECT_EQ(cases, 12);
}

// The lifted shape of exact landmarks is the posed instance itself, in the camera frame.
TEST(PhotoFit, LiftsExactLandmarksOntoThePosedInstance) {
  std::mt19937 rng(11);
  const ShapeModel pdm = test::randomPdm(rng, 40, 5);
  const Photograph ph = photograph(pdm, rng, 640, 480, 600, 500, 20);
  PhotoFit fit;
  fit.camera = ph.camera;
  fit.fit.pose = ph.pose;
  fit.fit.p = ph.p;
  const Points3 lifted = liftedPhotographShape(pdm, fit, ph.landmarks);
  const Points3 posed = shapeInstance(pdm, ph.p);
  for (Eigen::Index i = 0; i < posed.cols(); ++i)
    EXPECT_LT((lifted.col(i) - ph.pose.apply(posed.col(i))).norm(), 1e-9);
}

// Curves across the patch's sides (common/contour_slide.h) for its vertices beyond 50 mm of the
// midline, the base pose's camera 450 mm in front (-z).
std::vector<ContourCurve> sideCurves(const ShapeModel& pdm) {
  std::vector<ContourCurve> curves;
  const Points3 mean = shapeInstance(pdm, Eigen::VectorXd());
  for (Eigen::Index k = 0; k < mean.cols(); ++k) {
    if (std::abs(mean(0, k)) < 50) continue;
    ContourCurve c;
    c.vertex = static_cast<int>(k);
    c.outward =
        mean(0, k) > 0 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d(-Eigen::Vector3d::UnitX());
    c.forward = -Eigen::Vector3d::UnitZ();
    c.lateral = std::abs(mean(0, k));
    c.depth = 50;
    placeCurve(mean.col(k), Eigen::Vector3d(0, 0, -450), &c);
    curves.push_back(c);
  }
  return curves;
}

// Landmarks whose contour points slid to a turned face's silhouette: the fits that slide the
// same curves (fixed focal and unknown focal) recover them exactly, the fixed-point fit cannot,
// and the lifted shape slides the contour back to the PDM's convention.
TEST(PhotoFit, SlidingContourLandmarksAreFittedAndLiftedInThePdmsConvention) {
  std::mt19937 rng(13);
  const ShapeModel pdm = test::randomPdm(rng, 60, 6);
  const std::vector<ContourCurve> curves = sideCurves(pdm);
  ASSERT_GE(curves.size(), 6u);
  Photograph ph = photograph(pdm, rng, 800, 600, 700, 600, 35);
  ph.landmarks.points =
      projectPoints(ph.camera, ph.pose, slidShape(curves, shapeInstance(pdm, ph.p), ph.pose));
  PhotoFitOptions options;
  options.fit.prior_weight = 0.01;
  const PdmFit fixed = fitPdmToLandmarks(pdm, ph.camera, ph.landmarks, options.fit);
  options.fit.contour_curves = curves;
  const PdmFit sliding = fitPdmToLandmarks(pdm, ph.camera, ph.landmarks, options.fit);
  EXPECT_LT(sliding.rms_px, 0.02);
  EXPECT_LT(rotationAngleDeg(sliding.pose.R, ph.pose.R), 0.05);
  EXPECT_GT(fixed.rms_px, 10 * sliding.rms_px + 0.3);
  const PhotoFit photo = fitPdmToPhotograph(pdm, 800, 600, ph.landmarks, options);
  EXPECT_LT(photo.fit.rms_px, 0.05);
  EXPECT_NEAR(photo.camera.K(0, 0) / 700, 1.0, 0.02);
  // Lifted at the truth: every vertex, the contour's slid back, is the unslid instance posed.
  PhotoFit truth;
  truth.camera = ph.camera;
  truth.fit.pose = ph.pose;
  truth.fit.p = ph.p;
  const Points3 lifted = liftedPhotographShape(pdm, truth, ph.landmarks, curves);
  const Points3 posed = shapeInstance(pdm, ph.p);
  for (Eigen::Index i = 0; i < posed.cols(); ++i)
    EXPECT_LT((lifted.col(i) - ph.pose.apply(posed.col(i))).norm(), 1e-6) << "vertex " << i;
}

// Landmarks of no face the PDM explains: the same points shuffled.
TEST(PhotoFit, LandmarksOfNoFaceAreImplausible) {
  std::mt19937 rng(3);
  const ShapeModel pdm = test::randomPdm(rng, 60, 8);
  Photograph ph = photograph(pdm, rng, 800, 600, 700, 700, 10);
  std::shuffle(ph.landmarks.points.begin(), ph.landmarks.points.end(), rng);
  const PhotoFit fit = fitPdmToPhotograph(pdm, 800, 600, ph.landmarks);
  const std::optional<std::string> why = implausiblePhotoFit(pdm, fit, ph.landmarks);
  ASSERT_TRUE(why.has_value());
}

// A folder of photographs: each bad one is named and left out (67 points, an image that does
// not decode, no landmark file, landmarks of no face), the good ones are fitted; a folder with
// no usable photograph is an Error naming it.
TEST(PhotoFit, BadPhotographsAreNamedAndLeftOut) {
  const std::string dir = test::makeScratchDir("photo-fit-bad");
  std::mt19937 rng(5);
  Model model;
  model.pdm = test::randomPdm(rng, 68, 6);
  model.landmark_count = 68;
  const cv::Mat grey(600, 800, CV_8UC1, cv::Scalar(90));
  auto write = [&](const std::string& stem, const std::vector<Eigen::Vector2d>& points) {
    ASSERT_TRUE(cv::imwrite(dir + "/" + stem + ".jpg", grey));
    Landmarks2D lm;
    lm.points = points;
    writePts(dir + "/" + stem + ".pts", lm);
  };
  const Photograph ph = photograph(model.pdm, rng, 800, 600, 700, 700, 10);
  write("good", ph.landmarks.points);
  std::vector<Eigen::Vector2d> short_list = ph.landmarks.points;
  short_list.pop_back();
  write("sixty-seven", short_list);
  std::vector<Eigen::Vector2d> shuffled = ph.landmarks.points;
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  write("shuffled", shuffled);
  writePts(dir + "/corrupt.pts", ph.landmarks);
  std::ofstream(dir + "/corrupt.jpg") << "not a JPEG";
  ASSERT_TRUE(cv::imwrite(dir + "/unannotated.jpg", grey));
  std::vector<std::string> images;
  for (const char* stem : {"good", "sixty-seven", "shuffled", "corrupt", "unannotated"})
    images.push_back(dir + "/" + stem + ".jpg");
  PhotographReport report;
  const std::vector<PhotographFit> fits = fitPhotographs(model, images, dir, {}, &report);
  ASSERT_EQ(fits.size(), 1u);
  EXPECT_EQ(fits[0].image, dir + "/good.jpg");
  EXPECT_EQ(report.listed, 5);
  ASSERT_EQ(report.left_out.size(), 4u);
  for (const char* name : {"sixty-seven.pts", "shuffled.pts", "corrupt.jpg", "unannotated.jpg"}) {
    bool named = false;
    for (const std::string& line : report.left_out) named |= line.find(name) != std::string::npos;
    EXPECT_TRUE(named) << name << " is not named in the report";
  }
  // The good one's mesh lands on its landmarks.
  const std::vector<TextureSample> samples = photographTextureSamples(model, fits);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].view, kPhotographView);
  EXPECT_LT((samples[0].vertices[0] - ph.landmarks.points[0]).norm(), 3.0);
  PhotographReport none;
  try {
    fitPhotographs(model, {dir + "/corrupt.jpg", dir + "/unannotated.jpg"}, dir, {}, &none);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aam25d
