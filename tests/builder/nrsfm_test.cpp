#include "builder/nrsfm.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "builder/gpa.h"
#include "common/error.h"
#include "datasets/synthetic_face.h"
#include "test_data.h"

namespace aam25d {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A known deforming 3D shape seen by scaled-orthographic cameras with pixel noise.
struct NrsfmScene {
  Points3 mean;
  std::vector<Points3> modes;
  std::vector<Points3> shapes;  // per frame, object frame
  std::vector<std::vector<Eigen::Vector2d>> frames;
};

NrsfmScene makeScene(int modes, int frames, double noise_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> xy(-30, 30), depth(-15, 15), angle(-35 * kDeg, 35 * kDeg),
      scale(2, 4), shift(100, 500);
  std::normal_distribution<double> normal(0, 1);
  const int v = 40;
  NrsfmScene s;
  s.mean.resize(3, v);
  for (int i = 0; i < v; ++i) s.mean.col(i) = Eigen::Vector3d(xy(rng), xy(rng), depth(rng));
  s.mean = s.mean.colwise() - s.mean.rowwise().mean();
  const double size = s.mean.norm();
  for (int k = 0; k < modes; ++k) {
    Points3 m(3, v);
    for (int i = 0; i < v; ++i) m.col(i) = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    m = m.colwise() - m.rowwise().mean();
    s.modes.push_back(m * ((k == 0 ? 0.08 : 0.05) * size / m.norm()));
  }
  for (int f = 0; f < frames; ++f) {
    Points3 shape = s.mean;
    for (int k = 0; k < modes; ++k) shape += normal(rng) * s.modes[k];
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const double c = scale(rng);
    const Eigen::Vector2d t(shift(rng), shift(rng));
    std::vector<Eigen::Vector2d> image(v);
    for (int i = 0; i < v; ++i)
      image[i] = c * R.topRows<2>() * shape.col(i) + t +
                 noise_px * Eigen::Vector2d(normal(rng), normal(rng));
    s.shapes.push_back(shape);
    s.frames.push_back(image);
  }
  return s;
}

// The similarity (rotation, scale, optional mirror z -> -z) that best maps the recovered mean
// onto the true one: orthography cannot tell a shape from its depth-mirrored copy.
struct Alignment {
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();  // scale * R * mirror
  double rms = std::numeric_limits<double>::infinity();
};

Alignment alignToTruth(const Points3& recovered, const Points3& truth) {
  Alignment best;
  for (const double mirror : {1.0, -1.0}) {
    const Eigen::Matrix3d Mz = Eigen::Vector3d(1, 1, mirror).asDiagonal();
    const Points3 src = Mz * recovered;
    const Eigen::Matrix3d R = optimalRotation(src, truth);
    const double scale = truth.cwiseProduct(R * src).sum() / src.squaredNorm();
    const double rms = std::sqrt((scale * R * src - truth).squaredNorm() / truth.cols());
    if (rms < best.rms) best = {scale * R * Mz, rms};
  }
  return best;
}

// Largest principal angle (degrees) between the spans of two sets of 3v-vectors.
double largestPrincipalAngle(const std::vector<Points3>& a, const std::vector<Points3>& b) {
  const auto basis = [](const std::vector<Points3>& s) {
    Eigen::MatrixXd m(3 * s[0].cols(), s.size());
    for (size_t j = 0; j < s.size(); ++j) m.col(j) = pointsToShape(s[j]);
    return Eigen::MatrixXd(Eigen::HouseholderQR<Eigen::MatrixXd>(m).householderQ() *
                           Eigen::MatrixXd::Identity(m.rows(), m.cols()));
  };
  const Eigen::MatrixXd c = basis(a).transpose() * basis(b);
  const double smallest_cos = Eigen::JacobiSVD<Eigen::MatrixXd>(c).singularValues().minCoeff();
  return std::acos(std::min(1.0, smallest_cos)) / kDeg;
}

TEST(Nrsfm, RecoversDeformingShapeBasis) {
  const NrsfmScene scene = makeScene(2, 120, 0.3, 7);
  NrsfmOptions options;
  options.modes = 2;
  const NrsfmResult r = nrsfmEmPpca(scene.frames, options);
  ASSERT_EQ(r.modes.size(), 2u);
  ASSERT_EQ(r.cameras.size(), 120u);
  ASSERT_EQ(r.shapes.size(), 120u);

  const Alignment al = alignToTruth(r.mean, scene.mean);
  std::vector<Points3> truth{scene.mean}, recovered{al.A * r.mean};
  for (int k = 0; k < 2; ++k) {
    truth.push_back(scene.modes[k]);
    recovered.push_back(al.A * r.modes[k]);
  }
  const double angle = largestPrincipalAngle(truth, recovered);
  const double size = std::sqrt(scene.mean.squaredNorm() / scene.mean.cols());
  double shape_sq = 0;
  for (size_t f = 0; f < r.shapes.size(); ++f)
    shape_sq += (al.A * r.shapes[f] - scene.shapes[f]).squaredNorm() / scene.mean.cols();
  const double shape_rms = std::sqrt(shape_sq / r.shapes.size());
  std::printf(
      "deforming: %d iterations, rms %.3f px, noise_sd %.3f px, mean rms %.3f (size %.1f),"
      " largest principal angle %.2f deg, per-frame shape rms %.3f (%.2f %%)\n",
      r.iterations, r.rms, r.noise_sd, al.rms, size, angle, shape_rms, 100 * shape_rms / size);
  EXPECT_LT(r.rms, 0.5);
  EXPECT_NEAR(r.noise_sd, 0.3, 0.05);
  EXPECT_LT(angle, 5.0);
  EXPECT_LT(shape_rms, 0.03 * size);
  // The cameras carry each frame's centroid and map the reconstruction onto the frame.
  for (size_t f = 0; f < r.cameras.size(); f += 17) {
    const std::vector<Eigen::Vector2d> p = r.cameras[f].project(r.shapes[f]);
    double e = 0;
    for (size_t i = 0; i < p.size(); ++i) e += (p[i] - scene.frames[f][i]).squaredNorm();
    EXPECT_LT(std::sqrt(e / p.size()), 1.0);
  }
}

// The case: the 68 landmarks of a deforming synthetic face (the canonical mesh with 3
// smooth deformations, datasets/synthetic_face.h) in known head poses (yaw +-30, pitch +-20,
// roll +-10 degrees), scaled-orthographic, 0.3 px noise: the basis must span the true
// deformations up to the ambiguity of orthography: the similarity and depth flip alignToTruth
// undoes, and within the modes, the parts that are a scaling or a small rotation of the mean,
// which each frame's camera absorbs (the face's width and height modes scale it in part).
TEST(Nrsfm, RecoversTheDeformationsOfASyntheticFace) {
  const TexturedMesh mesh = loadCanonicalFaceMesh(test::repoData("canonical_face_model.obj"));
  const SyntheticFaceModel face = makeSyntheticFaceModel(mesh, 4, 5);
  const std::vector<int> lm = ibug68LandmarkVertices();
  const int v = static_cast<int>(lm.size()), V = static_cast<int>(mesh.vertices.cols());
  auto atLandmarks = [&](const Eigen::VectorXd& s) {
    Points3 P(3, v);
    for (int k = 0; k < v; ++k)
      P.col(k) = Eigen::Vector3d(s[lm[k]], s[V + lm[k]], s[2 * V + lm[k]]);
    return P;
  };
  Points3 mean = atLandmarks(face.mean);
  const Eigen::Vector3d centre = mean.rowwise().mean();
  mean = mean.colwise() - centre;
  std::vector<Points3> modes;
  for (int j = 2; j < face.numModes(); ++j) {
    Points3 m = atLandmarks(face.stddev[j] * face.modes.col(j));
    modes.push_back(m.colwise() - m.rowwise().mean());
  }
  std::mt19937 rng(12);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<std::vector<Eigen::Vector2d>> frames;
  for (int f = 0; f < 150; ++f) {
    Points3 shape = mean;
    for (const Points3& m : modes) shape += g(rng) * m;
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(10 * kDeg * u(rng), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(30 * kDeg * u(rng), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(20 * kDeg * u(rng), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    std::vector<Eigen::Vector2d> image(v);
    for (int k = 0; k < v; ++k)
      image[k] = 1.6 * R.topRows<2>() * shape.col(k) + Eigen::Vector2d(320, 240) +
                 0.3 * Eigen::Vector2d(g(rng), g(rng));
    frames.push_back(image);
  }
  NrsfmOptions options;
  options.modes = 3;
  const NrsfmResult r = nrsfmEmPpca(frames, options);
  const Alignment al = alignToTruth(r.mean, mean);
  // The directions a camera absorbs: the mean and its infinitesimal rotations.
  Eigen::MatrixXd absorbed(3 * v, 4);
  absorbed.col(0) = pointsToShape(mean);
  for (int axis = 0; axis < 3; ++axis) {
    Points3 turned(3, v);
    for (int k = 0; k < v; ++k) turned.col(k) = Eigen::Vector3d::Unit(axis).cross(mean.col(k));
    absorbed.col(1 + axis) = pointsToShape(turned);
  }
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(absorbed).householderQ() *
                            Eigen::MatrixXd::Identity(3 * v, 4);
  auto observable = [&](const Points3& m) {
    const Eigen::VectorXd s = pointsToShape(m);
    return shapeToPoints(Eigen::VectorXd(s - Q * (Q.transpose() * s)));
  };
  std::vector<Points3> recovered, truth;
  for (const Points3& m : r.modes) recovered.push_back(observable(al.A * m));
  for (const Points3& m : modes) truth.push_back(observable(m));
  const double angle = largestPrincipalAngle(recovered, truth);
  std::printf(
      "synthetic face: rms %.3f px, %d iterations, mean aligned within %.3f mm, largest "
      "principal angle %.2f deg\n",
      r.rms, r.iterations, al.rms, angle);
  EXPECT_LT(r.rms, 0.5);
  EXPECT_LT(angle, 8.0);  // measured 3.3
}

TEST(Nrsfm, RecoversRigidShape) {
  const NrsfmScene scene = makeScene(0, 60, 0.3, 3);
  NrsfmOptions options;
  options.modes = 1;
  const NrsfmResult r = nrsfmEmPpca(scene.frames, options);
  const Alignment al = alignToTruth(r.mean, scene.mean);
  const double size = std::sqrt(scene.mean.squaredNorm() / scene.mean.cols());
  double worst = 0;
  for (const Points3& s : r.shapes)
    worst = std::max(worst, std::sqrt((al.A * s - scene.mean).squaredNorm() / s.cols()));
  std::printf(
      "rigid: %d iterations, rms %.3f px, mean Procrustes rms %.3f (size %.1f), worst "
      "frame %.3f, mode norm %.3f\n",
      r.iterations, r.rms, al.rms, size, worst, r.modes[0].norm());
  EXPECT_LT(r.rms, 0.5);
  EXPECT_LT(al.rms, 0.01 * size);
  EXPECT_LT(worst, 0.02 * size);
}

TEST(Nrsfm, AffineShapeModelFromReconstruction) {
  const NrsfmScene scene = makeScene(2, 120, 0.3, 7);
  NrsfmOptions options;
  options.modes = 2;
  const ShapeModel m = affineShapeModel(nrsfmEmPpca(scene.frames, options));
  const double orthonormality =
      (m.phi.transpose() * m.phi - Eigen::MatrixXd::Identity(m.modeCount(), m.modeCount()))
          .cwiseAbs()
          .maxCoeff();
  std::printf("affine model: %d modes, variances", m.modeCount());
  for (Eigen::Index k = 0; k < m.variances.size(); ++k) std::printf(" %.3g", m.variances[k]);
  std::printf(", |phi^T phi - I| %.1e\n", orthonormality);
  EXPECT_EQ(m.s0.size(), 3 * 40);
  EXPECT_EQ(m.phi.rows(), 3 * 40);
  EXPECT_GE(m.modeCount(), 2);
  EXPECT_LT(orthonormality, 1e-9);
  for (Eigen::Index k = 1; k < m.variances.size(); ++k)
    EXPECT_LE(m.variances[k], m.variances[k - 1]);
  // s0 is the mean in shapeToPoints' stacking: centred like the reconstruction.
  EXPECT_LT(shapeToPoints(m.s0).rowwise().mean().norm(), 1e-9 * m.s0.norm());
}

std::string errorOf(const std::vector<std::vector<Eigen::Vector2d>>& frames, int modes) {
  NrsfmOptions options;
  options.modes = modes;
  try {
    nrsfmEmPpca(frames, options);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Nrsfm, RefusesBadInput) {
  const NrsfmScene scene = makeScene(0, 10, 0.3, 5);
  auto frames = scene.frames;
  // 10 frames are enough for K = 3 (8) but not for K = 5 (12).
  const std::string few = errorOf(frames, 5);
  EXPECT_NE(few.find("too few frames"), std::string::npos) << few;

  auto mismatched = frames;
  mismatched[4].pop_back();
  const std::string counts = errorOf(mismatched, 1);
  EXPECT_NE(counts.find("different point counts"), std::string::npos) << counts;

  auto five = frames;
  for (auto& f : five) f.resize(5);
  const std::string points = errorOf(five, 1);
  EXPECT_NE(points.find("too few points"), std::string::npos) << points;

  auto nan = frames;
  nan[2][3].x() = std::numeric_limits<double>::quiet_NaN();
  const std::string finite = errorOf(nan, 1);
  EXPECT_NE(finite.find("not finite"), std::string::npos) << finite;
  std::printf("errors: '%s' / '%s' / '%s' / '%s'\n", few.c_str(), counts.c_str(), points.c_str(),
              finite.c_str());
}

}  // namespace
}  // namespace aam25d
