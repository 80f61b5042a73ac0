#include "common/warp.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "datasets/obj_mesh.h"
#include "datasets/synthetic_render.h"

namespace aam25d {
namespace {

// A gently curved 7x7 grid "face" (PDM frame, mm) and its triangles.
Model gridModel() {
  Model m;
  const int n = 7;
  Points3 P(3, n * n);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      const double x = -60 + 20.0 * c, y = -60 + 20.0 * r;
      P.col(r * n + c) = Eigen::Vector3d(x, y, 0.004 * (x * x + y * y));
    }
  for (int r = 0; r + 1 < n; ++r)
    for (int c = 0; c + 1 < n; ++c) {
      const int a = r * n + c;
      m.triangles.emplace_back(a, a + 1, a + n + 1);
      m.triangles.emplace_back(a, a + n + 1, a + n);
    }
  m.pdm.s0 = pointsToShape(P);
  m.pdm.phi = Eigen::MatrixXd::Zero(3 * n * n, 0);
  m.camera.K << 1200, 0, 512, 0, 1200, 384, 0, 0, 1;
  m.camera.D = Eigen::VectorXd::Zero(5);
  m.camera.D[0] = -0.05;
  m.camera.width = 1024;
  m.camera.height = 768;
  m.base_pose.t = Eigen::Vector3d(0, 0, 600);
  m.landmark_count = n * n;
  return m;
}

// Low-frequency texture: the warp's per-triangle affine approximation of the perspective map
// is then the only error.
float pattern(double x, double y) {
  return static_cast<float>(128 + 60 * std::sin(x / 9.0) * std::cos(y / 13.0) + 0.3 * x);
}

TEST(Warp, RendersAKnownTextureAndWarpsItBack) {
  Model model = gridModel();
  model.base_mesh = layoutBaseMesh(projectedMesh(model, {}, model.base_pose), model.triangles, 240);
  const TextureFrame frame = textureFrameOf(model);

  // The texture lives in the frame: a mesh vertex's UV is its frame position.
  cv::Mat texture(frame.height, frame.width, CV_8UC1);
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x)
      texture.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(pattern(x, y));
  TexturedMesh mesh;
  mesh.vertices = shapeToPoints(model.pdm.s0);
  mesh.triangles = model.triangles;
  for (const Eigen::Vector2d& v : frame.vertices)
    mesh.uv.emplace_back((v.x() + 0.5) / frame.width, 1.0 - (v.y() + 0.5) / frame.height);

  // A pose away from the base pose: 20 degrees of yaw, 10 of pitch, shifted.
  RigidTransform pose = model.base_pose;
  pose.R = (Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitX()))
               .toRotationMatrix();
  pose.t += Eigen::Vector3d(30, -20, 50);
  MeshRenderParams params;
  params.supersample = 2;
  const cv::Mat rendered =
      renderTexturedMesh(model.camera, pose, mesh, mesh.vertices, texture, params);

  int outside = -1;
  const Eigen::VectorXf back =
      warpToFrame(toGreyFloat(rendered), frame, projectedMesh(model, {}, pose), &outside);
  EXPECT_EQ(outside, 0);
  double err = 0, err_wrong = 0;
  RigidTransform wrong = pose;
  wrong.t.x() += 3;  // 3 mm off: about 5 px in the image
  const Eigen::VectorXf off =
      warpToFrame(toGreyFloat(rendered), frame, projectedMesh(model, {}, wrong));
  for (int i = 0; i < frame.pixelCount(); ++i) {
    const float truth = texture.at<uint8_t>(frame.pixels[i].y(), frame.pixels[i].x());
    err += std::abs(back[i] - truth);
    err_wrong += std::abs(off[i] - truth);
  }
  err /= frame.pixelCount();
  err_wrong /= frame.pixelCount();
  EXPECT_LT(err, 2.0);            // grey levels; the texture spans about 130
  EXPECT_GT(err_wrong, 4 * err);  // and the test can tell a wrong pose
}

TEST(Warp, BilinearSamplingIsExactOnLinearImages) {
  cv::Mat img(20, 30, CV_32F);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 30; ++x) img.at<float>(y, x) = 2.0f * x + 3.0f * y;
  Eigen::Matrix2Xd pos(2, 3);
  pos << 3.25, 10.5, 40, 7.75, 0.5, 5;
  int outside = 0;
  const Eigen::VectorXf v = sampleBilinear(img, pos, &outside);
  EXPECT_NEAR(v[0], 2 * 3.25 + 3 * 7.75, 1e-4);
  EXPECT_NEAR(v[1], 2 * 10.5 + 3 * 0.5, 1e-4);
  EXPECT_EQ(outside, 1);  // x = 40 is beyond the image: clamped to the border and counted
  EXPECT_NEAR(v[2], 2 * 29 + 3 * 5, 1e-4);
}

// Grey samples equal, bit for bit, the bilinear formula evaluated one position at a time (the
// vectorised steps keep its operations and their order): at positions inside, on the last row
// and column, outside (clamped and counted) and not finite, in runs that start and end anywhere
// within an 8-position step; and a piece [begin, end) fills only its own entries.
TEST(Warp, GreySamplesEqualThePerPositionFormulaExactly) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> inside_x(0, 63), inside_y(0, 47), wide(-10, 80);
  cv::Mat img(48, 64, CV_32F);
  cv::randu(img, 0, 255);
  const int n = 203;
  Eigen::Matrix2Xd pos(2, n);
  for (int i = 0; i < n; ++i) pos.col(i) << inside_x(rng), inside_y(rng);
  pos.col(17) << 63, 47;  // the last pixel exactly
  pos.col(40) << 63, 12.5;
  pos.col(41) << 20.25, 47;
  pos.col(90) << -3, 12;  // outside: counted and clamped
  pos.col(91) << 30, 70;
  pos.col(150) << std::nan(""), 3;
  pos.col(151) << 5, INFINITY;
  for (int i = 160; i < 170; ++i) pos.col(i) << wide(rng), wide(rng);
  int expected_outside = 0;
  Eigen::VectorXf expected(n);
  for (int i = 0; i < n; ++i) {
    double x = pos(0, i), y = pos(1, i);
    if (!(x >= 0 && y >= 0 && x <= 63 && y <= 47)) {
      ++expected_outside;
      x = std::isfinite(x) ? std::clamp(x, 0.0, 63.0) : 0.0;
      y = std::isfinite(y) ? std::clamp(y, 0.0, 47.0) : 0.0;
    }
    const int x0 = std::min(static_cast<int>(x), 62), y0 = std::min(static_cast<int>(y), 46);
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    const float a = img.at<float>(y0, x0), b = img.at<float>(y0, x0 + 1);
    const float c = img.at<float>(y0 + 1, x0), d = img.at<float>(y0 + 1, x0 + 1);
    expected[i] = (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
  }
  int outside = -1;
  const Eigen::VectorXf v = sampleBilinear(img, pos, &outside);
  EXPECT_EQ(outside, expected_outside);
  for (int i = 0; i < n; ++i) ASSERT_EQ(v[i], expected[i]) << "position " << i;
  for (const auto& [begin, end] : {std::pair{3, 29}, std::pair{85, 100}, std::pair{195, 203}}) {
    Eigen::VectorXf piece = Eigen::VectorXf::Constant(n, -1.f);
    sampleBilinearInto(img, pos, begin, end, &piece);
    for (int i = 0; i < n; ++i)
      ASSERT_EQ(piece[i], i >= begin && i < end ? expected[i] : -1.f) << "position " << i;
  }
}

TEST(Warp, IdentityMeshGivesTheFrameBack) {
  const TextureFrame f =
      makeTextureFrame({{1, 1}, {20, 1}, {20, 15}, {1, 15}}, {{0, 1, 2}, {0, 2, 3}}, 22, 17);
  const Eigen::Matrix2Xd pos = warpPositions(f, f.vertices);
  for (int i = 0; i < f.pixelCount(); ++i)
    EXPECT_LT((pos.col(i) - f.pixels[i].cast<double>()).norm(), 1e-12);
}

}  // namespace
}  // namespace aam25d
