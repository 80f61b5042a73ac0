#include "datasets/synthetic_render.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "datasets/synthetic_face.h"
#include "test_data.h"

namespace aam25d {
namespace {

Camera smallCamera(int w, int h, double f) {
  Camera c;
  c.width = w;
  c.height = h;
  c.K << f, 0, 0.5 * (w - 1), 0, f, 0.5 * (h - 1), 0, 0, 1;
  c.D = Eigen::VectorXd::Zero(5);
  return c;
}

// A square of side `size` mm in the z = 0 plane, centred on the origin, UVs covering the texture
// with its top-left (v = 1) at the -x,-y corner, wound so its outward normal faces -z.
TexturedMesh square(double size) {
  TexturedMesh m;
  const double h = size / 2;
  m.vertices.resize(3, 4);
  m.vertices << -h, h, h, -h,  //
      -h, -h, h, h,            //
      0, 0, 0, 0;
  m.uv = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}};
  return m;
}

RigidTransform at(double z, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  RigidTransform T;
  T.R = R;
  T.t = Eigen::Vector3d(0, 0, z);
  return T;
}

TEST(SyntheticRender, FlatSquareShowsItsTextureQuadrants) {
  Camera cam = smallCamera(200, 150, 200.0);
  cam.K(0, 2) = 100.0;  // puts the square's left edge on the centre of pixel column 80
  cam.K(1, 2) = 75.0;
  const TexturedMesh sq = square(100.0);  // 40 px wide at 500 mm
  cv::Mat tex(64, 64, CV_8UC3);
  tex(cv::Rect(0, 0, 32, 32)).setTo(cv::Scalar(200, 0, 0));
  tex(cv::Rect(32, 0, 32, 32)).setTo(cv::Scalar(0, 200, 0));
  tex(cv::Rect(0, 32, 32, 32)).setTo(cv::Scalar(0, 0, 200));
  tex(cv::Rect(32, 32, 32, 32)).setTo(cv::Scalar(100, 100, 100));
  MeshRenderParams params;
  params.background = cv::Scalar(10, 20, 30);
  cv::Mat depth;
  const cv::Mat image = renderTexturedMesh(cam, at(500), sq, sq.vertices, tex, params, &depth);
  ASSERT_EQ(image.type(), CV_8UC3);
  auto pixel = [&](const Eigen::Vector3d& X) {
    const Eigen::Vector2d p = projectPoint(cam, at(500).apply(X));
    return image.at<cv::Vec3b>(static_cast<int>(std::lround(p.y())),
                               static_cast<int>(std::lround(p.x())));
  };
  EXPECT_EQ(pixel({-25, -25, 0}), cv::Vec3b(200, 0, 0));  // top-left quadrant
  EXPECT_EQ(pixel({25, -25, 0}), cv::Vec3b(0, 200, 0));
  EXPECT_EQ(pixel({-25, 25, 0}), cv::Vec3b(0, 0, 200));
  EXPECT_EQ(pixel({25, 25, 0}), cv::Vec3b(100, 100, 100));
  EXPECT_EQ(image.at<cv::Vec3b>(5, 5), cv::Vec3b(10, 20, 30));
  // The square spans x = 80..120: pixel 80 is half covered (anti-aliased), 81 fully.
  EXPECT_EQ(image.at<cv::Vec3b>(60, 81), cv::Vec3b(200, 0, 0));
  const cv::Vec3b half = image.at<cv::Vec3b>(60, 80);
  EXPECT_NEAR(half[0], (200 + 10) / 2.0, 1.0);
  EXPECT_NEAR(half[1], (0 + 20) / 2.0, 1.0);
  EXPECT_EQ(image.at<cv::Vec3b>(60, 79), cv::Vec3b(10, 20, 30));
  EXPECT_NEAR(depth.at<double>(75, 100), 500.0, 1e-9);
  EXPECT_TRUE(std::isinf(depth.at<double>(5, 5)));

  // Culling: the same square turned around shows its back and disappears.
  params.cull_back_faces = true;
  const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const cv::Mat culled = renderTexturedMesh(cam, at(500, flip), sq, sq.vertices, tex, params);
  EXPECT_EQ(culled.at<cv::Vec3b>(75, 100), cv::Vec3b(10, 20, 30));
  const cv::Mat front = renderTexturedMesh(cam, at(500), sq, sq.vertices, tex, params);
  EXPECT_EQ(front.at<cv::Vec3b>(60, 90), cv::Vec3b(200, 0, 0));
}

TEST(SyntheticRender, TiltedSquareIsPerspectiveCorrect) {
  const Camera cam = smallCamera(160, 120, 150.0);
  const TexturedMesh sq = square(200.0);
  // Texture value = column, so the grey level tells the u coordinate the pixel sampled.
  cv::Mat tex(8, 256, CV_8UC3);
  for (int x = 0; x < 256; ++x) tex.col(x).setTo(cv::Scalar::all(x));
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(60 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  MeshRenderParams params;
  params.supersample = 1;
  const cv::Mat image = renderTexturedMesh(cam, at(400, R), sq, sq.vertices, tex, params);
  for (double a : {0.2, 0.35, 0.5, 0.65, 0.8}) {
    const Eigen::Vector3d X(-100 + 200 * a, 0, 0);
    const Eigen::Vector2d p = projectPoint(cam, at(400, R).apply(X));
    // Sample at the exact projection (bilinear over the pixel grid, which is locally linear).
    cv::Mat patch;
    cv::getRectSubPix(image, cv::Size(1, 1),
                      cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y())), patch);
    const double expected = a * 256 - 0.5;  // texel column of u = a
    EXPECT_NEAR(patch.at<cv::Vec3b>(0, 0)[0], expected, 2.0) << "a = " << a;
  }
}

void expectBoardFoundAt(const Camera& cam, const RigidTransform& pose, cv::Size corners,
                        double square, double tolerance, double* max_error) {
  ChessboardRenderParams params;
  params.noise_sigma = 1.0;
  const cv::Mat image = renderChessboard(cam, pose, corners, square, params);
  std::vector<cv::Point2f> found;
  ASSERT_TRUE(cv::findChessboardCorners(
      image, corners, found, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE));
  cv::cornerSubPix(image, found, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
  const std::vector<Eigen::Vector2d> exact = chessboardCornerPixels(cam, pose, corners, square);
  ASSERT_EQ(found.size(), exact.size());
  // OpenCV may number the corners from either end; match each to its nearest exact corner.
  *max_error = 0;
  for (const cv::Point2f& f : found) {
    double best = 1e9;
    for (const Eigen::Vector2d& e : exact)
      best = std::min(best, (e - Eigen::Vector2d(f.x, f.y)).norm());
    *max_error = std::max(*max_error, best);
  }
  EXPECT_LT(*max_error, tolerance);
}

RigidTransform boardPose(const Camera& cam, cv::Size corners, double square, double z) {
  RigidTransform T;
  T.R = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
  const Eigen::Vector3d centre(0.5 * (corners.width - 1) * square,
                               0.5 * (corners.height - 1) * square, 0);
  T.t = Eigen::Vector3d(10, -5, z) - T.R * centre;
  (void)cam;
  return T;
}

TEST(SyntheticRender, ChessboardEdgePixelsHoldTheirExactCoverage) {
  // Frontal board without blur: the pixel an edge crosses is the coverage-weighted mix of black
  // and white, to the 1/16 steps of the 4 x 4 n-rooks samples.
  const Camera cam = smallCamera(240, 180, 300.0);
  RigidTransform pose;
  pose.t = Eigen::Vector3d(-37.3, -21.9, 400.0);
  ChessboardRenderParams params;
  params.blur_sigma = 0;
  const cv::Mat image = renderChessboard(cam, pose, cv::Size(5, 4), 20.0, params);
  const std::vector<Eigen::Vector2d> px = chessboardCornerPixels(cam, pose, cv::Size(5, 4), 20.0);
  for (int k : {0, 6, 13}) {
    // Below corner k, left of it is white (black squares where (i + j) is even), right black.
    const Eigen::Vector2d c = px[k];
    const int row = static_cast<int>(std::lround(c.y())) + 4;
    const int col = static_cast<int>(std::lround(c.x()));
    const double left_fraction = std::clamp(c.x() - (col - 0.5), 0.0, 1.0);
    const int r = k / 5, cc = k % 5;
    const bool left_black = ((cc - 1) + r) % 2 == 0;
    const double left = left_black ? params.black : params.white;
    const double right = left_black ? params.white : params.black;
    const double expected = left * left_fraction + right * (1 - left_fraction);
    EXPECT_NEAR(image.at<uint8_t>(row, col), expected, (params.white - params.black) / 32 + 1)
        << "corner " << k;
  }
}

TEST(SyntheticRender, ChessboardIsDetectedAtItsExactCorners) {
  const Camera cam = smallCamera(480, 360, 450.0);
  const cv::Size corners(9, 6);
  double max_error = 0;
  expectBoardFoundAt(cam, boardPose(cam, corners, 25.0, 420.0), corners, 25.0, 0.12, &max_error);
  RecordProperty("max_corner_error_px", std::to_string(max_error));
  std::printf("pinhole board: max corner error %.4f px\n", max_error);
}

TEST(SyntheticRender, DistortedChessboardCornersFollowProjectPoint) {
  Camera cam = smallCamera(480, 360, 450.0);
  cam.D << -0.2, 0.1, 0.0008, -0.0006, 0.0;
  const cv::Size corners(9, 6);
  const RigidTransform pose = boardPose(cam, corners, 25.0, 330.0);
  // The distortion moves the corners by whole pixels, so this test tells distortion handling apart.
  Camera pinhole = cam;
  pinhole.D.setZero();
  const auto distorted = chessboardCornerPixels(cam, pose, corners, 25.0);
  const auto straight = chessboardCornerPixels(pinhole, pose, corners, 25.0);
  double max_shift = 0;
  for (size_t i = 0; i < distorted.size(); ++i)
    max_shift = std::max(max_shift, (distorted[i] - straight[i]).norm());
  EXPECT_GT(max_shift, 2.0);
  double max_error = 0;
  expectBoardFoundAt(cam, pose, corners, 25.0, 0.15, &max_error);
  std::printf(
      "distorted board: max corner error %.4f px (distortion moves corners up to %.2f px)\n",
      max_error, max_shift);
}

TEST(SyntheticRender, DistortedMeshRenderPutsTexelsAtProjectPoint) {
  Camera cam = smallCamera(200, 150, 200.0);
  cam.D << -0.2, 0.1, 0.0, 0.0, 0.0;
  const TexturedMesh sq = square(600.0);  // fills the view, so the distorted edges matter
  cv::Mat tex(256, 256, CV_8UC3);
  for (int y = 0; y < 256; ++y) {
    for (int x = 0; x < 256; ++x) tex.at<cv::Vec3b>(y, x) = cv::Vec3b(x, y, 128);
  }
  MeshRenderParams params;
  const UndistortionMap map = makeUndistortionMap(cam);
  params.undistortion = &map;
  const cv::Mat image = renderTexturedMesh(cam, at(500), sq, sq.vertices, tex, params);
  for (const Eigen::Vector3d& X : {Eigen::Vector3d(-200, -150, 0), Eigen::Vector3d(180, 120, 0),
                                   Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(-100, 140, 0)}) {
    const Eigen::Vector2d p = projectPoint(cam, at(500).apply(X));
    cv::Mat patch;
    cv::getRectSubPix(image, cv::Size(1, 1),
                      cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y())), patch);
    const double u = (X.x() + 300) / 600,
                 v_row = (X.y() + 300) / 600;  // texture column/row fractions
    EXPECT_NEAR(patch.at<cv::Vec3b>(0, 0)[0], u * 256 - 0.5, 1.5) << X.transpose();
    EXPECT_NEAR(patch.at<cv::Vec3b>(0, 0)[1], v_row * 256 - 0.5, 1.5) << X.transpose();
  }
  // A wrong map (another camera's) is refused rather than silently used.
  Camera other = cam;
  other.width = 100;
  EXPECT_THROW(renderTexturedMesh(other, at(500), sq, sq.vertices, tex, params), Error);
}

TEST(SyntheticRender, ProceduralFaceTextureHasFeaturesWhereTheLandmarksAre) {
  const TexturedMesh mesh = loadCanonicalFaceMesh(test::repoData("canonical_face_model.obj"));
  const std::vector<int> lm = ibug68LandmarkVertices();
  const cv::Mat tex = makeProceduralFaceTexture(mesh, lm, 256, 3);
  ASSERT_EQ(tex.type(), CV_8UC3);
  auto texel = [&](int landmark_a, int landmark_b) {
    const Eigen::Vector2d t = 0.5 * (mesh.uv[lm[landmark_a]] + mesh.uv[lm[landmark_b]]);
    return tex.at<cv::Vec3b>(static_cast<int>((1 - t.y()) * 256), static_cast<int>(t.x() * 256));
  };
  const cv::Vec3b cheek = texel(2, 31);
  const cv::Vec3b lip = texel(50, 61);  // upper lip
  const cv::Vec3b brow = texel(19, 19);
  const cv::Vec3b pupil = texel(37, 40);  // eye centre
  EXPECT_GT(cheek[2], 150);               // skin: red-dominant, bright
  EXPECT_GT(cheek[2], cheek[0]);
  EXPECT_LT(lip[1], cheek[1] - 30);   // lips lose green
  EXPECT_LT(brow[2], cheek[2] - 60);  // brows are dark
  EXPECT_LT(pupil[2], 120);
  cv::Scalar mean, stddev;
  cv::meanStdDev(tex, mean, stddev);
  EXPECT_GT(stddev[1], 5.0);  // textured, not flat
  // Deterministic in the seed.
  EXPECT_EQ(cv::norm(tex, makeProceduralFaceTexture(mesh, lm, 256, 3), cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace aam25d
