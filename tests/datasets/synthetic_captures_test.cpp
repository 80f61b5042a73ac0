#include "datasets/synthetic_captures.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "common/error.h"
#include "datasets/landmark_io.h"
#include "datasets/synthetic_render.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

const TexturedMesh& canonicalMesh() {
  static const TexturedMesh mesh =
      loadCanonicalFaceMesh(test::repoData("canonical_face_model.obj"));
  return mesh;
}

// Small images keep the test fast; the geometry (field of view) matches the defaults.
SyntheticCaptureParams smallParams(int cameras) {
  SyntheticCaptureParams p;
  p.num_cameras = cameras;
  p.num_faces = 2;
  p.num_board_views = 2;
  p.image_width = 320;
  p.image_height = 240;
  p.focal_px = 375.0;
  p.texture_size = 256;
  p.seed = 7;
  return p;
}

TEST(SyntheticFace, LandmarksAreDistinctAndTheJawIsTheBoundary) {
  const TexturedMesh& mesh = canonicalMesh();
  const std::vector<int> lm = ibug68LandmarkVertices();
  ASSERT_EQ(lm.size(), 68u);
  EXPECT_EQ(std::set<int>(lm.begin(), lm.end()).size(), 68u);
  std::map<std::pair<int, int>, int> edges;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      ++edges[{std::min(a, b), std::max(a, b)}];
    }
  }
  std::set<int> boundary;
  for (const auto& [e, count] : edges) {
    if (count == 1) boundary.insert({e.first, e.second});
  }
  for (int i = 0; i <= 16; ++i) EXPECT_TRUE(boundary.count(lm[i])) << "jaw point " << i;
  const Points3& P = mesh.vertices;
  // Face frame: x to the image right, y down, nose tip nearest the viewer (most negative z).
  EXPECT_LT(P(0, lm[36]), P(0, lm[45]));  // right eye's outer corner on the image left
  EXPECT_LT(P(1, lm[27]), P(1, lm[30]));  // nose bridge above the tip
  EXPECT_LT(P(1, lm[51]), P(1, lm[57]));  // upper lip above the lower
  Eigen::Index tip;
  P.row(2).minCoeff(&tip);
  EXPECT_EQ(tip, lm[30]);
  EXPECT_NEAR((P.col(lm[36]) - P.col(lm[45])).norm(), 88.9, 0.5);  // outer eye corners, mm
  // Symmetric pairs mirror each other.
  for (const auto& [a, b] : {std::pair<int, int>{0, 16}, {36, 45}, {48, 54}, {31, 35}}) {
    EXPECT_NEAR(P(0, lm[a]), -P(0, lm[b]), 1e-9);
    EXPECT_NEAR(P(1, lm[a]), P(1, lm[b]), 1e-9);
  }
}

TEST(SyntheticFace, ModelIsOrthonormalRigidFreeAndDeterministic) {
  const TexturedMesh& mesh = canonicalMesh();
  const SyntheticFaceModel m = makeSyntheticFaceModel(mesh, 3, 6);
  ASSERT_EQ(m.modes.rows(), 3 * 468);
  ASSERT_EQ(m.numModes(), 6);
  EXPECT_LT((m.modes.transpose() * m.modes - Eigen::MatrixXd::Identity(6, 6)).norm(), 1e-9);
  const Points3 mean = shapeToPoints(m.mean);
  const Eigen::Vector3d c = mean.rowwise().mean();
  for (int j = 0; j < 6; ++j) {
    const Points3 d = shapeToPoints(m.modes.col(j));
    EXPECT_LT(d.rowwise().sum().norm(), 1e-9);  // no translation
    Eigen::Vector3d torque = Eigen::Vector3d::Zero();
    for (Eigen::Index i = 0; i < d.cols(); ++i) torque += (mean.col(i) - c).cross(d.col(i));
    EXPECT_LT(torque.norm(), 1e-7);  // no rotation
    const double max_mm = (d * m.stddev[j]).colwise().norm().maxCoeff();
    EXPECT_GT(max_mm, 1.5);
    EXPECT_LT(max_mm, 10.0);
  }
  const SyntheticFaceModel again = makeSyntheticFaceModel(mesh, 3, 6);
  EXPECT_EQ((again.modes - m.modes).norm(), 0.0);
  EXPECT_NE((makeSyntheticFaceModel(mesh, 4, 6).stddev - m.stddev).norm(), 0.0);
  std::mt19937 rng(1);
  Eigen::VectorXd b;
  const Eigen::VectorXd s = sampleSyntheticFace(m, rng, &b);
  EXPECT_LT((s - m.mean - m.modes * b).norm(), 1e-9);
  EXPECT_LE((b.array().abs() / m.stddev.array()).maxCoeff(), 3.0);
  TexturedMesh small;
  small.vertices = Points3::Zero(3, 3);
  EXPECT_THROW(makeSyntheticFaceModel(small, 1), Error);
}

TEST(SyntheticCaptures, RigIsVergedAndCameraOneIsTheReference) {
  SyntheticCaptureParams p = smallParams(3);
  const Rig rig = makeSyntheticRig(p);
  ASSERT_EQ(rig.size(), 3u);
  EXPECT_EQ(rig.poses[0].R, Eigen::Matrix3d::Identity());
  EXPECT_EQ(rig.poses[0].t, Eigen::Vector3d::Zero());
  // Camera centres 200 mm apart on a line; every camera sees the face point near its centre.
  const Eigen::Vector3d c2 = rig.poses[1].inverse().t, c3 = rig.poses[2].inverse().t;
  EXPECT_NEAR(c2.norm(), 200.0, 1e-9);
  EXPECT_NEAR(c3.norm(), 400.0, 1e-9);
  // The optical axes meet 600 mm in front of the middle camera (the face point).
  auto axis = [&](size_t i) {
    return std::pair<Eigen::Vector3d, Eigen::Vector3d>{rig.poses[i].inverse().t,
                                                       rig.poses[i].R.transpose().col(2)};
  };
  const auto [o1, d1] = axis(0);
  const auto [o3, d3] = axis(2);
  // Closest points of the two axes: solve for the parameters along each.
  Eigen::Matrix2d A;
  A << d1.dot(d1), -d1.dot(d3), d1.dot(d3), -d3.dot(d3);
  const Eigen::Vector2d st = A.inverse() * Eigen::Vector2d((o3 - o1).dot(d1), (o3 - o1).dot(d3));
  const Eigen::Vector3d p1 = o1 + st[0] * d1, p3 = o3 + st[1] * d3;
  EXPECT_LT((p1 - p3).norm(), 1e-6);
  EXPECT_NEAR((p1 - c2).norm(), 600.0, 1e-6);
  EXPECT_LT(std::abs(axis(1).second.dot(p1 - c2) / (p1 - c2).norm() - 1.0), 1e-9);
  for (size_t i = 0; i < rig.size(); ++i) {
    EXPECT_TRUE(rig.cameras[i].hasDistortion());
    EXPECT_NEAR(rig.cameras[i].K(0, 0), 375.0, 375.0 * 0.011);
  }
}

TEST(SyntheticCaptures, WritesImagesLandmarksAndExactTruth) {
  const std::string dir = test::makeScratchDir("synth");
  const SyntheticCaptureParams p = smallParams(2);
  int calls = 0;
  const SyntheticCaptureTruth truth =
      generateSyntheticCaptures(dir, p, canonicalMesh(), cv::Mat(), [&](int, int) { ++calls; });
  EXPECT_EQ(calls, (p.num_faces + p.num_board_views) * p.num_cameras);
  ASSERT_EQ(truth.faces.size(), 2u);
  ASSERT_EQ(truth.boards.size(), 2u);
  for (const char* rel :
       {"calib/cam1/board_000.png", "calib/cam2/board_001.png", "faces/cam1/face_000.png",
        "faces/cam2/face_001.png", "faces/cam2/face_001.pts", "texture.png", "truth.json"}) {
    EXPECT_TRUE(fs::is_regular_file(fs::path(dir) / rel)) << rel;
  }
  const cv::Mat face_image = cv::imread(dir + "/faces/cam1/face_000.png");
  EXPECT_EQ(face_image.size(), cv::Size(320, 240));

  double noise_sq = 0;
  int noise_n = 0, visible_count = 0;
  for (const SyntheticFace& f : truth.faces) {
    const Points3 vertices = shapeToPoints(f.shape);
    for (int k = 0; k < 68; ++k) {
      const Eigen::Vector3d X = f.head_pose.apply(vertices.col(truth.landmark_vertices[k]));
      EXPECT_LT((X - f.landmarks3d.col(k)).norm(), 1e-9);
    }
    // The face sits about 600 mm in front of the cameras, its size metric.
    EXPECT_NEAR(f.landmarks3d.row(2).mean(), 600.0 - 50.0, 60.0);
    for (size_t i = 0; i < truth.rig.size(); ++i) {
      const Landmarks2D pts =
          readPts(dir + "/faces/" + truth.camera_names[i] + "/" + f.name + ".pts");
      ASSERT_EQ(pts.size(), 68u);
      for (int k = 0; k < 68; ++k) {
        const Eigen::Vector2d exact =
            projectPoint(truth.rig.cameras[i], truth.rig.poses[i].apply(f.landmarks3d.col(k)));
        EXPECT_LT((exact - f.landmarks2d[i][k]).norm(), 1e-9);
        EXPECT_LT((pts.points[k] - f.noisy[i].points[k]).norm(), 1e-6);
        noise_sq += (pts.points[k] - exact).squaredNorm();
        ++noise_n;
        // Far-side jaw points (the mesh boundary), the upper inner lip behind the lower lip and
        // the mouth corners of an opened mouth can be hidden; brows, eyes, nose bridge and the
        // outer lips between the corners never are at these poses.
        if ((k >= 17 && k <= 30) || (k >= 36 && k <= 47) || (k >= 49 && k <= 53) ||
            (k >= 55 && k <= 59)) {
          EXPECT_TRUE(f.visible[i][k]) << f.name << " camera " << i << " landmark " << k;
        }
        visible_count += f.visible[i][k];
      }
    }
  }
  EXPECT_GT(visible_count, 0.75 * noise_n);
  const double noise_rms = std::sqrt(noise_sq / (2 * noise_n));
  EXPECT_GT(noise_rms, 0.3);
  EXPECT_LT(noise_rms, 0.7);

  // Boards: truth corners are projectPoint of the board corners, and the detector finds them.
  for (const SyntheticBoardView& b : truth.boards) {
    for (size_t i = 0; i < truth.rig.size(); ++i) {
      const auto exact = chessboardCornerPixels(truth.rig.cameras[i], truth.rig.poses[i] * b.pose,
                                                p.board_inner_corners, p.board_square_mm);
      for (size_t k = 0; k < exact.size(); ++k)
        EXPECT_LT((exact[k] - b.corners[i][k]).norm(), 1e-9);
    }
  }
  const cv::Mat board = cv::imread(dir + "/calib/cam2/board_001.png", cv::IMREAD_GRAYSCALE);
  std::vector<cv::Point2f> found;
  EXPECT_TRUE(cv::findChessboardCorners(board, p.board_inner_corners, found));

  // truth.json reads back to the same numbers.
  const SyntheticCaptureTruth back = readSyntheticCaptureTruth(dir + "/truth.json");
  ASSERT_EQ(back.faces.size(), truth.faces.size());
  EXPECT_LT((back.rig.cameras[1].K - truth.rig.cameras[1].K).norm(), 1e-12);
  EXPECT_LT((back.rig.cameras[1].D - truth.rig.cameras[1].D).norm(), 1e-12);
  EXPECT_LT((back.rig.poses[1].t - truth.rig.poses[1].t).norm(), 1e-9);
  EXPECT_LT((back.model.modes - truth.model.modes).norm(), 1e-12);
  EXPECT_LT((back.faces[1].landmarks3d - truth.faces[1].landmarks3d).norm(), 1e-9);
  EXPECT_LT((back.faces[1].shape - truth.faces[1].shape).norm(), 1e-9);
  EXPECT_LT((back.faces[0].head_pose.R - truth.faces[0].head_pose.R).norm(), 1e-12);
  EXPECT_LT((back.boards[1].pose.t - truth.boards[1].pose.t).norm(), 1e-9);
  EXPECT_EQ(back.faces[0].landmarks2d[1][30], truth.faces[0].landmarks2d[1][30]);
  EXPECT_EQ(back.landmark_vertices, truth.landmark_vertices);
  EXPECT_EQ(back.params.seed, p.seed);
}

TEST(SyntheticCaptures, ThreeCamerasAndDeterminism) {
  const std::string a = test::makeScratchDir("synth3a"), b = test::makeScratchDir("synth3b");
  SyntheticCaptureParams p = smallParams(3);
  p.num_faces = 1;
  p.num_board_views = 1;
  const SyntheticCaptureTruth ta = generateSyntheticCaptures(a, p, canonicalMesh());
  const SyntheticCaptureTruth tb = generateSyntheticCaptures(b, p, canonicalMesh());
  EXPECT_TRUE(fs::is_regular_file(fs::path(a) / "faces/cam3/face_000.png"));
  EXPECT_TRUE(fs::is_regular_file(fs::path(a) / "calib/cam3/board_000.png"));
  EXPECT_EQ(ta.faces[0].landmarks2d[2], tb.faces[0].landmarks2d[2]);
  EXPECT_EQ(ta.faces[0].noisy[2].points, tb.faces[0].noisy[2].points);
  const cv::Mat ia = cv::imread(a + "/faces/cam3/face_000.png"),
                ib = cv::imread(b + "/faces/cam3/face_000.png");
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
}

TEST(SyntheticCaptures, BadParametersAndTruthFilesAreRefused) {
  SyntheticCaptureParams p = smallParams(2);
  p.num_cameras = 0;
  EXPECT_THROW(generateSyntheticCaptures(test::makeScratchDir("synth-bad"), p, canonicalMesh()),
               Error);
  const std::string dir = test::makeScratchDir("synth-truth");
  std::ofstream(dir + "/truth.json") << "{\"format\": \"something else\"}";
  EXPECT_THROW(readSyntheticCaptureTruth(dir + "/truth.json"), Error);
  std::ofstream(dir + "/broken.json") << "{\"format\": \"aam25d-synthetic-truth\", \"version\": 1}";
  try {
    readSyntheticCaptureTruth(dir + "/broken.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos);
  }
}

}  // namespace
}  // namespace aam25d
