#include "builder/multiview_reconstruction.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "builder/gpa.h"
#include "common/error.h"
#include "common/landmark_schemes.h"
#include "common/landmarks.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

Eigen::Matrix3d yawPitchRoll(double yaw_deg, double pitch_deg, double roll_deg) {
  const double d = M_PI / 180;
  return (Eigen::AngleAxisd(yaw_deg * d, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(pitch_deg * d, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(roll_deg * d, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

// A random face in the imm58 layout that matters here: points 13-20 and 21-28 are 8-point eye
// outlines about 64 mm apart, 0-12 a jaw line, the rest spread over the face; all on a face-like
// curved surface (x right, y down, z away from the viewer, mm), then randomly scaled and bumped.
Points3 randomFace(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, 3);
  const double scale = 1 + 0.1 * u(rng);
  Points3 X(3, 58);
  for (int i = 0; i < 58; ++i) {
    double x, y;
    if (i <= 12) {
      const double a = M_PI * (1 - i / 12.0);  // right ear -> chin -> left ear
      x = 70 * std::cos(a);
      y = 20 + 70 * std::sin(a);
    } else if (i <= 28) {
      const double side = i <= 20 ? 1 : -1;
      const double a = 2 * M_PI * ((i - 13) % 8) / 8.0;
      x = side * 32 + 14 * std::cos(a);
      y = -30 + 5 * std::sin(a);
    } else {
      x = 55 * u(rng);
      y = -45 + 115 * (u(rng) + 1) / 2;
    }
    const double q = 1 - std::pow(x / 85, 2) - std::pow(y / 130, 2);
    const double nose = 25 * std::exp(-(x * x + std::pow(y - 10, 2)) / (2 * 15.0 * 15.0));
    X.col(i) << x, y, 80 * (1 - std::sqrt(std::max(q, 0.0))) - nose;
    X.col(i) += Eigen::Vector3d(g(rng), g(rng), g(rng));
  }
  return scale * X;
}

struct SyntheticSet {
  std::vector<MultiviewSubject> subjects;
  std::vector<Points3> truth;  // in the first view's camera frame
  std::vector<std::vector<RigidTransform>> poses;
};

SyntheticSet makeSyntheticSet(int count, double f, double noise_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, noise_px);
  const Eigen::Vector2d centre(319.5, 239.5);
  SyntheticSet set;
  for (int s = 0; s < count; ++s) {
    const Points3 face = randomFace(rng);
    // IMM-like: frontal, turned to each side by about 30 degrees, frontal again.
    const double yaw[4] = {3 * u(rng), 30 + 5 * u(rng), -30 + 5 * u(rng), 3 * u(rng)};
    MultiviewSubject subject;
    subject.name = std::to_string(s);
    subject.width = 640;
    subject.height = 480;
    std::vector<RigidTransform> world_to_view;
    for (int k = 0; k < 4; ++k) {
      RigidTransform T;
      T.R = yawPitchRoll(yaw[k], 6 * u(rng), 4 * u(rng));
      T.t << 20 * u(rng), 20 * u(rng), 600 + 100 * u(rng);
      world_to_view.push_back(T);
      Landmarks2D lm;
      lm.scheme = "imm58";
      lm.source = "synthetic-" + subject.name + "-" + std::to_string(k);
      for (int i = 0; i < 58; ++i) {
        const Eigen::Vector3d Xc = T.apply(face.col(i));
        lm.points.push_back(f * Xc.head<2>() / Xc.z() + centre + Eigen::Vector2d(g(rng), g(rng)));
      }
      subject.views.push_back(lm);
      subject.images.push_back(lm.source + ".jpg");
    }
    // Truth in the subject frame the reconstruction uses: the first view's camera.
    Points3 truth(3, 58);
    for (int i = 0; i < 58; ++i) truth.col(i) = world_to_view[0].apply(face.col(i));
    std::vector<RigidTransform> poses;
    for (int k = 0; k < 4; ++k) poses.push_back(world_to_view[k] * world_to_view[0].inverse());
    set.subjects.push_back(std::move(subject));
    set.truth.push_back(truth);
    set.poses.push_back(poses);
  }
  return set;
}

double rmsAfterSimilarity(const Points3& estimate, const Points3& truth) {
  const Points3 aligned = alignSimilarity(estimate, truth);
  return std::sqrt((aligned - truth).squaredNorm() / truth.cols());
}

std::vector<int> jaw() { return findLandmarkScheme("imm58", 58)->contour; }  // points 0-12

TEST(MultiviewReconstruction, RecoversFocalShapesAndPosesOfSyntheticFaces) {
  const double f = 800;
  const SyntheticSet set = makeSyntheticSet(12, f, 0.5, 21);
  MultiviewOptions options;
  options.scheme = "imm58";
  options.contour_landmarks = jaw();  // rigid here: exercises the contour triangulation
  const MultiviewResult result = reconstructMultiview(set.subjects, options);
  EXPECT_TRUE(result.converged);
  EXPECT_NEAR(result.focal_px, f, 0.02 * f);
  EXPECT_NEAR(result.camera.K(0, 2), 319.5, 1e-12);
  EXPECT_NEAR(result.mean_ipd_mm, 63, 1e-6);
  EXPECT_LT(result.rms_px, 0.8);  // 2D noise of 0.5 px per axis: 0.71 px point distance
  double worst = 0;
  for (size_t s = 0; s < set.subjects.size(); ++s) {
    const double e = rmsAfterSimilarity(result.shapes[s], set.truth[s]);
    worst = std::max(worst, e);
    EXPECT_LT(e, 1.0) << "subject " << s;
    for (int k = 1; k < 4; ++k) {
      const double angle =
          Eigen::AngleAxisd(result.view_poses[s][k].R.transpose() * set.poses[s][k].R).angle();
      // Exact without noise; at 0.5 px up to about 1.4 deg, traded against the translation
      // (turning about the camera or about the face looks alike at 600 mm).
      EXPECT_LT(angle * 180 / M_PI, 2.0) << "subject " << s << " view " << k;
    }
  }
  std::cout << "synthetic: focal " << result.focal_px << " px (true " << f << "), rms "
            << result.rms_px << " px, worst shape error " << worst << " mm\n";
}

TEST(MultiviewReconstruction, GivenFocalStaysFixedAndEqualDistanceKeepsRelativeSizes) {
  const SyntheticSet set = makeSyntheticSet(6, 900, 0.3, 5);
  MultiviewOptions options;
  options.scheme = "imm58";
  options.contour_landmarks = std::vector<int>{};
  options.focal_px = 900;
  options.equal_subject_distance = true;
  const MultiviewResult result = reconstructMultiview(set.subjects, options);
  EXPECT_EQ(result.focal_px, 900);
  EXPECT_NEAR(result.mean_ipd_mm, 63, 1e-6);
  for (size_t s = 0; s < set.subjects.size(); ++s) {
    EXPECT_LT(rmsAfterSimilarity(result.shapes[s], set.truth[s]), 1.0);
    // Every subject now sits at the same mean depth of its first view.
    EXPECT_NEAR(result.shapes[s].row(2).mean(), result.shapes[0].row(2).mean(), 1e-6);
  }
}

TEST(MultiviewReconstruction, RejectsInconsistentInput) {
  SyntheticSet set = makeSyntheticSet(2, 800, 0, 1);
  MultiviewOptions options;
  options.scheme = "custom58";  // no known eyes: the scale prior cannot be applied
  EXPECT_THROW(reconstructMultiview(set.subjects, options), Error);
  options.scheme = "imm58";
  set.subjects[1].views[2].points.pop_back();
  try {
    reconstructMultiview(set.subjects, options);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("synthetic-1-2"), std::string::npos) << e.what();
  }
}

// A small IMM-like folder: NN-K?.jpg with NN-K?.dat beside them.
void writeImmFolder(const std::string& dir, int persons, const std::vector<int>& views,
                    int points) {
  const cv::Mat image(48, 64, CV_8UC1, cv::Scalar(128));
  for (int p = 1; p <= persons; ++p)
    for (int k : views) {
      char stem[32];
      std::snprintf(stem, sizeof stem, "%02d-%dm", p, k);
      cv::imwrite(dir + "/" + stem + ".jpg", image);
      std::ofstream dat(dir + "/" + stem + ".dat");
      for (int i = 1; i <= points; ++i) dat << i << " " << 10 + i % 7 << " " << 10 + i % 5 << "\n";
    }
}

TEST(MultiviewReconstruction, CollectsSubjectsByPersonAndView) {
  const std::string dir = test::makeScratchDir("multiview-collect");
  writeImmFolder(dir, 3, {1, 3, 4, 5}, 58);
  std::ofstream(dir + "/README.txt") << "not an image\n";
  const auto subjects = collectMultiviewSubjects(dir, {4, 1});
  ASSERT_EQ(subjects.size(), 3u);
  EXPECT_EQ(subjects[2].name, "03");
  ASSERT_EQ(subjects[2].views.size(), 2u);
  EXPECT_EQ(fs::path(subjects[2].images[0]).filename().string(), "03-4m.jpg");
  EXPECT_EQ(subjects[2].views[1].size(), 58u);
  EXPECT_EQ(subjects[2].width, 64);
  EXPECT_EQ(subjects[2].height, 48);
  fs::remove_all(dir);
}

TEST(MultiviewReconstruction, CollectNamesMissingViewsAndWrongCounts) {
  std::string dir = test::makeScratchDir("multiview-missing");
  writeImmFolder(dir, 2, {1, 3}, 58);
  fs::remove(dir + "/02-3m.jpg");
  try {
    collectMultiviewSubjects(dir, {1, 3});
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("person 02 has no view 3"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);

  dir = test::makeScratchDir("multiview-count");
  writeImmFolder(dir, 2, {1, 3}, 58);
  {
    std::ofstream dat(dir + "/02-1m.dat");
    for (int i = 1; i <= 57; ++i) dat << i << " 10 10\n";
  }
  try {
    collectMultiviewSubjects(dir, {1, 3});
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("02-1m.dat"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("57 landmarks"), std::string::npos) << e.what();
  }
  fs::remove(dir + "/02-1m.dat");
  EXPECT_THROW(collectMultiviewSubjects(dir, {1, 3}), Error);  // no landmark file
  fs::remove_all(dir);
}

// The real IMM faces, views 1 (frontal), 3 and 4 (turned about 30 degrees each way) and 5
// (frontal, spot light). Bounds measured on the 30 persons (Huber 2 px, jaw 0-12 as contour):
// reprojection RMS over all 58 points 4.9 px, per subject 3.2-8.6 px (the largest: person 19,
// whose face is the largest in the image); without the sliding jaw points 2.75 px, about what
// hand annotation of 640x480 images gives. The focal length is weakly determined by these
// annotations (the fixed-point RMS changes by 0.01 px between f = 800 and 4000), so only a
// plausible range is checked.
TEST(MultiviewReconstruction, ReconstructsAllImmSubjects) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  const std::vector<MultiviewSubject> subjects =
      collectMultiviewSubjects(test::sharedData("imm"), {1, 3, 4, 5});
  ASSERT_EQ(subjects.size(), 30u);
  MultiviewOptions options;
  options.scheme = "imm58";
  options.contour_landmarks = jaw();
  const MultiviewResult result = reconstructMultiview(subjects, options);
  EXPECT_TRUE(result.converged);
  EXPECT_LT(result.rms_px, 5.5);
  for (size_t s = 0; s < subjects.size(); ++s)
    EXPECT_LT(result.subject_rms_px[s], 10.0) << "person " << subjects[s].name;
  // Field of view between about 9 and 50 degrees across the 640 px width.
  EXPECT_GT(result.focal_px, 690);
  EXPECT_LT(result.focal_px, 4000);
  EXPECT_NEAR(result.mean_ipd_mm, 63, 1e-6);
  double width = 0, fixed2 = 0;
  long fixed_count = 0;
  for (size_t s = 0; s < subjects.size(); ++s) {
    width += (result.shapes[s].col(0) - result.shapes[s].col(12)).norm() / subjects.size();
    for (size_t k = 0; k < subjects[s].views.size(); ++k)
      for (int i = 13; i < 58; ++i) {
        const Eigen::Vector3d Xc = result.view_poses[s][k].apply(result.shapes[s].col(i));
        const Eigen::Vector2d pixel =
            result.focal_px * Xc.head<2>() / Xc.z() + Eigen::Vector2d(319.5, 239.5);
        fixed2 += (pixel - subjects[s].views[k].points[i]).squaredNorm();
        ++fixed_count;
      }
  }
  const double fixed_rms = std::sqrt(fixed2 / fixed_count);
  EXPECT_LT(fixed_rms, 3.2);
  // Between the outermost jaw points (at ear level): adult face breadths are 120-160 mm.
  EXPECT_GT(width, 120);
  EXPECT_LT(width, 160);
  std::cout << "IMM: focal " << result.focal_px << " px, rms " << result.rms_px
            << " px (without the jaw " << fixed_rms << " px), mean face width " << width << " mm\n";
}

}  // namespace
}  // namespace aam25d
