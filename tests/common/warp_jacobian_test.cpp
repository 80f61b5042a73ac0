#include "common/warp_jacobian.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <cmath>
#include <functional>
#include <random>

#include "common/contour_slide.h"
#include "common/projection.h"
#include "common/shape.h"
#include "common/warp.h"

namespace aam25d {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::MatrixXd randomMatrix(std::mt19937& rng, int rows, int cols, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd m(rows, cols);
  for (int c = 0; c < cols; ++c)
    for (int r = 0; r < rows; ++r) m(r, c) = scale * u(rng);
  return m;
}

// A 10-vertex curved "face" (centre plus a ring of 9, fan triangles), 3 random orthonormal
// modes, a rotated and shifted base pose and a camera with strong distortion.
Model smallModel(std::mt19937& rng) {
  const int ring = 9, v = ring + 1, n = 3;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Points3 P(3, v);
  P.col(0) = Eigen::Vector3d(0, 0, -25);
  for (int i = 0; i < ring; ++i) {
    const double a = 2 * kPi * i / ring, r = 60 + 10 * u(rng);
    const double x = r * std::cos(a), y = 1.2 * r * std::sin(a);
    P.col(i + 1) = Eigen::Vector3d(x, y, 0.004 * (x * x + y * y) - 25 + 3 * u(rng));
  }
  Model m;
  for (int i = 0; i < ring; ++i) m.triangles.emplace_back(0, 1 + i, 1 + (i + 1) % ring);
  m.pdm.s0 = pointsToShape(P);
  m.pdm.phi =
      Eigen::HouseholderQR<Eigen::MatrixXd>(randomMatrix(rng, 3 * v, n, 1.0)).householderQ() *
      Eigen::MatrixXd::Identity(3 * v, n);
  m.pdm.variances = Eigen::Vector3d(100, 49, 16);
  m.camera.K << 900, 0.7, 330, 0, 910, 250, 0, 0, 1;
  m.camera.D.resize(8);
  m.camera.D << -0.3, 0.12, 0.004, -0.003, -0.02, 0.05, -0.01, 0.004;
  m.camera.width = 640;
  m.camera.height = 480;
  m.base_pose.R = (Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitZ()))
                      .toRotationMatrix();
  m.base_pose.t = Eigen::Vector3d(15, -10, 420);
  m.landmark_count = v;
  return m;
}

// Accumulated pose offset: the mean shape rotated 40 degrees about y (PDM frame) and shifted.
Eigen::VectorXd rotatedOffset(const Eigen::VectorXd& s0) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(40 * kPi / 180, Eigen::Vector3d::UnitY()).matrix();
  Points3 P = R * shapeToPoints(s0);
  P.colwise() += Eigen::Vector3d(8, -5, 12);
  return pointsToShape(P) - s0;
}

// Central differences of f (any vector output) with a relative step.
Eigen::MatrixXd numericJacobian(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                const Eigen::VectorXd& x0) {
  const Eigen::Index m = f(x0).size();
  Eigen::MatrixXd J(m, x0.size());
  for (Eigen::Index j = 0; j < x0.size(); ++j) {
    const double h = 1e-6 * std::max(1.0, std::abs(x0[j]));
    Eigen::VectorXd a = x0, b = x0;
    a[j] += h;
    b[j] -= h;
    J.col(j) = (f(a) - f(b)) / (2 * h);
  }
  return J;
}

// Largest entry error relative to the largest entry of the reference.
double relativeError(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric) {
  return (analytic - numeric).cwiseAbs().maxCoeff() / numeric.cwiseAbs().maxCoeff();
}

Eigen::VectorXd flatten(const std::vector<Eigen::Vector2d>& xs) {
  Eigen::VectorXd out(2 * xs.size());
  for (size_t k = 0; k < xs.size(); ++k) out.segment<2>(2 * k) = xs[k];
  return out;
}

Eigen::VectorXd flatten(const Eigen::Matrix2Xd& xs) {
  return Eigen::Map<const Eigen::VectorXd>(xs.data(), xs.size());  // column-major: x, y, ...
}

// The texture frame over the projected base mesh, shifted to a small frame; with `band` > 0 it
// also holds the pixels within `band` of the outline (extrapolated weights).
TextureFrame frameOf(const Model& m, double band = 0) {
  std::vector<Eigen::Vector2d> s0p = projectedInstance(m, {}, {}, {});
  Eigen::Vector2d lo = s0p[0], hi = s0p[0];
  for (const auto& x : s0p) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  const double pad = 2 + std::ceil(band);
  for (auto& x : s0p) x += Eigen::Vector2d(pad, pad) - lo;
  return makeTextureFrame(s0p, m.triangles, static_cast<int>(hi.x() - lo.x() + 2 * pad) + 1,
                          static_cast<int>(hi.y() - lo.y() + 2 * pad) + 1, band);
}

TEST(WarpJacobian, PoseBasisHasTheStructureOfEq5) {
  std::mt19937 rng(1);
  const Model m = smallModel(rng);
  const Eigen::VectorXd s_psi = rotatedOffset(m.pdm.s0);
  const Eigen::MatrixXd psi = poseBasis(m.pdm.s0, s_psi);
  const int v = m.pdm.vertexCount();
  ASSERT_EQ(psi.rows(), 3 * v);
  ASSERT_EQ(psi.cols(), 6);
  const Points3 B = shapeToPoints(m.pdm.s0 + s_psi);
  for (int k = 0; k < v; ++k) {
    const double X = B(0, k), Y = B(1, k), Z = B(2, k);
    Eigen::Matrix<double, 3, 6> expected;
    expected << 0, Z, -Y, 1, 0, 0, -Z, 0, X, 0, 1, 0, Y, -X, 0, 0, 0, 1;
    Eigen::Matrix<double, 3, 6> got;
    got << psi.row(k), psi.row(v + k), psi.row(2 * v + k);
    EXPECT_EQ(got, expected) << "vertex " << k;
  }
  // Without an offset it is evaluated at s0.
  EXPECT_EQ(poseBasis(m.pdm.s0, {}), poseBasis(m.pdm.s0, Eigen::VectorXd::Zero(3 * v)));
}

TEST(WarpJacobian, SmallPoseIncrementIsTheRigidMotionToFirstOrder) {
  std::mt19937 rng(2);
  const Model m = smallModel(rng);
  const Eigen::VectorXd s_psi = rotatedOffset(m.pdm.s0);
  const Eigen::VectorXd p = randomMatrix(rng, 3, 1, 10.0);
  Eigen::VectorXd q0(6);
  q0 << 0.3, -0.5, 0.4, 2.0, -3.0, 1.5;  // direction; scaled by eps below
  const Points3 base = shapeToPoints(m.pdm.s0 + s_psi);
  double previous = 0;
  for (double eps : {1e-2, 5e-3, 2.5e-3}) {
    const Eigen::VectorXd q = eps * q0;
    const Eigen::Vector3d w = q.head<3>();
    const Eigen::Matrix3d R = Eigen::AngleAxisd(w.norm(), w.normalized()).matrix();
    Points3 rigid = R * base;
    rigid.colwise() += q.tail<3>();
    const Eigen::VectorXd expected = pointsToShape(rigid) + m.pdm.phi * p;
    const double err = (pdmInstance(m.pdm, p, q, s_psi) - expected).cwiseAbs().maxCoeff();
    // Second-order remainder: |R - I - w^| |b| <= |w|^2 |b| / 2 (|b| < 150 mm here).
    EXPECT_LT(err, 0.5 * w.squaredNorm() * 150);
    if (previous > 0) {
      EXPECT_NEAR(previous / err, 4.0, 0.1);  // halving eps quarters it
    }
    previous = err;
  }
  // q = 0 is exactly the offset shape.
  EXPECT_LT(
      (pdmInstance(m.pdm, p, Eigen::VectorXd::Zero(6), s_psi) - (m.pdm.s0 + s_psi + m.pdm.phi * p))
          .cwiseAbs()
          .maxCoeff(),
      1e-12);
}

TEST(WarpJacobian, ProjectionMatchesProjectPointAndItsJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(3);
  const Model m = smallModel(rng);
  double worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    // Off-axis points (normalised radius up to ~0.6) so the distortion terms matter.
    const Eigen::Vector3d Xc =
        Eigen::Vector3d(randomMatrix(rng, 3, 1, 1.0)).cwiseProduct(Eigen::Vector3d(250, 250, 100)) +
        Eigen::Vector3d(0, 0, 500);
    auto f = [&](const Eigen::VectorXd& X) -> Eigen::VectorXd { return projectPoint(m.camera, X); };
    const double err = relativeError(projectionJacobian(m.camera, Xc), numericJacobian(f, Xc));
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-7);
  }
  std::printf("projectionJacobian: max relative FD error %.3g\n", worst);
  // projectedInstance is projectPoint under the base pose.
  const auto xs = projectedInstance(m, {}, {}, {});
  const Points3 P = shapeToPoints(m.pdm.s0);
  for (int k = 0; k < m.pdm.vertexCount(); ++k)
    EXPECT_LT((xs[k] - projectPoint(m.camera, m.base_pose.apply(P.col(k)))).norm(), 1e-9);
}

class WarpJacobianFD : public ::testing::TestWithParam<bool> {};  // param: far pose offset

TEST_P(WarpJacobianFD, VertexAndWarpJacobiansMatchFiniteDifferences) {
  std::mt19937 rng(GetParam() ? 11 : 12);
  const Model m = smallModel(rng);
  // The frame with an outline band: its outside pixels move by the extrapolated weights, and
  // the analytic Jacobians must hold there too.
  const TextureFrame frame = frameOf(m, 6);
  ASSERT_GT(frame.pixelCount(), frameOf(m).pixelCount() + 200);
  const Eigen::VectorXd s_psi =
      GetParam() ? rotatedOffset(m.pdm.s0) : Eigen::VectorXd::Zero(m.pdm.s0.size());
  double worst_vp = 0, worst_vq = 0, worst_wp = 0, worst_wq = 0;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd p = randomMatrix(rng, 3, 1, 15.0);
    Eigen::VectorXd q(6);
    q << randomMatrix(rng, 3, 1, 0.08), randomMatrix(rng, 3, 1, 10.0);

    const VertexJacobians vj = vertexJacobians(m, p, q, s_psi);
    auto vertices_p = [&](const Eigen::VectorXd& x) {
      return flatten(projectedInstance(m, x, q, s_psi));
    };
    auto vertices_q = [&](const Eigen::VectorXd& x) {
      return flatten(projectedInstance(m, p, x, s_psi));
    };
    const double e_vp = relativeError(vj.dp, numericJacobian(vertices_p, p));
    const double e_vq = relativeError(vj.dq, numericJacobian(vertices_q, q));

    const WarpJacobians wj = warpJacobians(frame, vj);
    ASSERT_EQ(wj.dp.rows(), 2 * frame.pixelCount());
    auto warp_p = [&](const Eigen::VectorXd& x) {
      return flatten(warpPositions(frame, projectedInstance(m, x, q, s_psi)));
    };
    auto warp_q = [&](const Eigen::VectorXd& x) {
      return flatten(warpPositions(frame, projectedInstance(m, p, x, s_psi)));
    };
    const double e_wp = relativeError(wj.dp, numericJacobian(warp_p, p));
    const double e_wq = relativeError(wj.dq, numericJacobian(warp_q, q));
    EXPECT_LT(e_vp, 1e-6);
    EXPECT_LT(e_vq, 1e-6);
    EXPECT_LT(e_wp, 1e-6);
    EXPECT_LT(e_wq, 1e-6);
    worst_vp = std::max(worst_vp, e_vp);
    worst_vq = std::max(worst_vq, e_vq);
    worst_wp = std::max(worst_wp, e_wp);
    worst_wq = std::max(worst_wq, e_wq);
  }
  std::printf("offset %s: max relative FD error dx/dp %.3g dx/dq %.3g dW/dp %.3g dW/dq %.3g\n",
              GetParam() ? "40deg" : "zero", worst_vp, worst_vq, worst_wp, worst_wq);
}

INSTANTIATE_TEST_SUITE_P(PoseOffset, WarpJacobianFD, ::testing::Bool());

// The offset X -> R(w) offset(X) + t after an increment q = (w, t) (fitter/internal/pose.h's fold).
RigidTransform incremented(const RigidTransform& offset, const Eigen::VectorXd& q) {
  const Eigen::Vector3d w = q.head<3>();
  const double angle = w.norm();
  const Eigen::Matrix3d R = angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                                      : Eigen::Matrix3d::Identity();
  return {R * offset.R, R * offset.t + q.tail<3>()};
}

RigidTransform turnedOffset() {
  return {Eigen::AngleAxisd(40 * kPi / 180, Eigen::Vector3d::UnitY()).matrix(),
          Eigen::Vector3d(8, -5, 12)};
}

TEST(WarpJacobian, PosedInstanceIsTheDeformedShapeMovedRigidly) {
  std::mt19937 rng(21);
  const Model m = smallModel(rng);
  const Eigen::VectorXd p = randomMatrix(rng, 3, 1, 15.0);
  const RigidTransform T = turnedOffset();
  const Points3 deformed = shapeToPoints(m.pdm.s0 + m.pdm.phi * p);
  const Points3 posed = shapeToPoints(posedInstance(m.pdm, p, T));
  EXPECT_LT(((T.R * deformed).colwise() + T.t - posed).cwiseAbs().maxCoeff(), 1e-9);
  // With p = 0 it is eq. 1's instance (s0 + s_psi), and without rotation too.
  const Eigen::VectorXd s_psi = poseOffsetShape(m.pdm.s0, T);
  EXPECT_LT((posedInstance(m.pdm, {}, T) - pdmInstance(m.pdm, {}, {}, s_psi)).norm(), 1e-9);
  const RigidTransform shift{Eigen::Matrix3d::Identity(), Eigen::Vector3d(3, 4, -5)};
  EXPECT_LT(
      (posedInstance(m.pdm, p, shift) - pdmInstance(m.pdm, p, {}, poseOffsetShape(m.pdm.s0, shift)))
          .norm(),
      1e-9);
  // Turned, eq. 1 leaves Phi p unturned: the two differ by (R - I) Phi p.
  const double apart =
      (posedInstance(m.pdm, p, T) - pdmInstance(m.pdm, p, {}, s_psi)).cwiseAbs().maxCoeff();
  EXPECT_GT(apart, 1.0);
  const std::vector<Eigen::Vector2d> x = projectedPosedInstance(m, p, T);
  for (int k = 0; k < m.pdm.vertexCount(); ++k) {
    const Eigen::Vector3d X(posed(0, k), posed(1, k), posed(2, k));
    EXPECT_LT((x[k] - projectPoint(m.camera, m.base_pose.apply(X))).norm(), 1e-9);
  }
}

TEST(WarpJacobian, PosedVertexJacobiansMatchFiniteDifferencesOfTheIncrement) {
  std::mt19937 rng(22);
  const Model m = smallModel(rng);
  for (const RigidTransform& T : {RigidTransform{}, turnedOffset()}) {
    double worst_p = 0, worst_q = 0;
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd p = randomMatrix(rng, 3, 1, 15.0);
      const VertexJacobians J = posedVertexJacobians(m, p, T);
      auto of_p = [&](const Eigen::VectorXd& x) {
        return flatten(projectedPosedInstance(m, x, T));
      };
      auto of_q = [&](const Eigen::VectorXd& q) {
        return flatten(projectedPosedInstance(m, p, incremented(T, q)));
      };
      worst_p = std::max(worst_p, relativeError(J.dp, numericJacobian(of_p, p)));
      worst_q =
          std::max(worst_q, relativeError(J.dq, numericJacobian(of_q, Eigen::VectorXd::Zero(6))));
    }
    EXPECT_LT(worst_p, 1e-6);
    EXPECT_LT(worst_q, 1e-6);
    std::printf("posed, offset %s: max relative FD error dx/dp %.3g dx/dq %.3g\n",
                T.R.isIdentity() ? "zero" : "40deg", worst_p, worst_q);
  }
}

// smallModel with curves across its sides (common/contour_slide.h): the ring vertices away
// from the midline slide toward the camera (-z in the PDM frame) or away from it.
Model slidingModel(std::mt19937& rng) {
  Model m = smallModel(rng);
  const int v = m.pdm.vertexCount();
  for (int k = 1; k < v; ++k) {
    const Eigen::Vector3d X(m.pdm.s0[k], m.pdm.s0[v + k], m.pdm.s0[2 * v + k]);
    if (std::abs(X.x()) < 30) continue;
    ContourCurve c;
    c.vertex = k;
    c.outward = X.x() > 0 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d(-Eigen::Vector3d::UnitX());
    c.forward = -Eigen::Vector3d::UnitZ();
    c.lateral = std::abs(X.x());
    c.depth = 40;
    placeCurve(X, cameraCentreInPdm(m), &c);
    m.contour_curves.push_back(c);
  }
  return m;
}

TEST(WarpJacobian, SlidingContourJacobiansMatchFiniteDifferencesOfTheIncrement) {
  std::mt19937 rng(23);
  const Model m = slidingModel(rng);
  ASSERT_GE(m.contour_curves.size(), 4u);
  Model fixed = m;
  fixed.contour_curves.clear();
  const RigidTransform half_turn{
      Eigen::AngleAxisd(20 * kPi / 180, Eigen::Vector3d::UnitY()).matrix(),
      Eigen::Vector3d(4, 2, 6)};
  for (const RigidTransform& T : {half_turn, turnedOffset()}) {
    const Eigen::VectorXd p = randomMatrix(rng, 3, 1, 15.0);
    const VertexJacobians J = posedVertexJacobians(m, p, T);
    const VertexJacobians J_fixed = posedVertexJacobians(fixed, p, T);
    auto of_q = [&](const Eigen::VectorXd& q) {
      return flatten(projectedPosedInstance(m, p, incremented(T, q)));
    };
    auto of_p = [&](const Eigen::VectorXd& x) { return flatten(projectedPosedInstance(m, x, T)); };
    const Eigen::MatrixXd numeric_q = numericJacobian(of_q, Eigen::VectorXd::Zero(6));
    EXPECT_LT(relativeError(J.dq, numeric_q), 1e-6);
    EXPECT_LT(relativeError(J.dp, numericJacobian(of_p, p)), 1e-6);
    // The slide's own term, on the sliding vertices' rows: present, and right.
    for (const ContourCurve& c : m.contour_curves) {
      const Eigen::MatrixXd slide =
          J.dq.middleRows(2 * c.vertex, 2) - J_fixed.dq.middleRows(2 * c.vertex, 2);
      const Eigen::MatrixXd numeric_slide =
          numeric_q.middleRows(2 * c.vertex, 2) - J_fixed.dq.middleRows(2 * c.vertex, 2);
      // A vertex whose slide is clamped (the near cheek) has none: differences' rounding only.
      const double scale = J_fixed.dq.middleRows(2 * c.vertex, 2).cwiseAbs().maxCoeff();
      if (slide.cwiseAbs().maxCoeff() == 0) {
        EXPECT_LT(numeric_slide.cwiseAbs().maxCoeff(), 1e-6 * scale) << "vertex " << c.vertex;
        continue;
      }
      EXPECT_LT(relativeError(slide, numeric_slide), 1e-5) << "vertex " << c.vertex;
    }
    const double moved = (J.dq - J_fixed.dq).cwiseAbs().maxCoeff();
    EXPECT_GT(moved, 0.01 * J_fixed.dq.cwiseAbs().maxCoeff());
  }
}

TEST(WarpJacobian, SlidingContourLeavesTheBasePoseAndTheOtherVerticesAlone) {
  std::mt19937 rng(24);
  const Model m = slidingModel(rng);
  Model fixed = m;
  fixed.contour_curves.clear();
  const Eigen::VectorXd p = randomMatrix(rng, 3, 1, 15.0);
  // At the base pose every contour vertex is its curve's silhouette already.
  const Eigen::VectorXd at_base = posedInstance(m, p, RigidTransform{});
  EXPECT_LT((at_base - posedInstance(fixed.pdm, p, RigidTransform{})).cwiseAbs().maxCoeff(), 1e-9);
  // Turned, the contour vertices move and no other does.
  const Points3 slid = shapeToPoints(posedInstance(m, p, turnedOffset()));
  const Points3 still = shapeToPoints(posedInstance(fixed.pdm, p, turnedOffset()));
  std::vector<bool> sliding(m.pdm.vertexCount(), false);
  for (const ContourCurve& c : m.contour_curves) sliding[c.vertex] = true;
  int moved = 0;
  for (int k = 0; k < m.pdm.vertexCount(); ++k) {
    const double d = (slid.col(k) - still.col(k)).norm();
    if (!sliding[k]) {
      EXPECT_LT(d, 1e-9) << "vertex " << k;
    }
    moved += d > 1.0;
  }
  EXPECT_GE(moved, 2);
}

TEST(WarpJacobian, SparseSumEqualsTheSumOverAllVertexImages) {
  // Eq. 41 literally: sum over every vertex k of its weight image times d x_k / dp.
  std::mt19937 rng(5);
  const Model m = smallModel(rng);
  const TextureFrame frame = frameOf(m);
  const Eigen::VectorXd s_psi = rotatedOffset(m.pdm.s0);
  Eigen::VectorXd q(6);
  q << 0.02, -0.03, 0.01, 1, 2, -3;
  const VertexJacobians vj = vertexJacobians(m, randomMatrix(rng, 3, 1, 10.0), q, s_psi);
  const WarpJacobians wj = warpJacobians(frame, vj);
  Eigen::MatrixXd dp = Eigen::MatrixXd::Zero(wj.dp.rows(), wj.dp.cols());
  Eigen::MatrixXd dq = Eigen::MatrixXd::Zero(wj.dq.rows(), 6);
  for (int k = 0; k < m.pdm.vertexCount(); ++k)
    for (const auto& [i, w] : frame.vertex_pixels[k]) {
      dp.middleRows(2 * i, 2) += w * vj.dp.middleRows(2 * k, 2);
      dq.middleRows(2 * i, 2) += w * vj.dq.middleRows(2 * k, 2);
    }
  EXPECT_LT((dp - wj.dp).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((dq - wj.dq).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(WarpJacobian, WithoutDistortionMatchesAppendixA) {
  // Eqs. 43 and A.2-A.3 with M0 = K [R0 | t0]: d x_k / d p_i = (xi1 Xi3 - Xi1 xi3) / Xi3^2.
  std::mt19937 rng(6);
  Model m = smallModel(rng);
  m.camera.D.setZero();
  const Eigen::VectorXd s_psi = rotatedOffset(m.pdm.s0);
  const Eigen::VectorXd p = randomMatrix(rng, 3, 1, 10.0);
  Eigen::VectorXd q(6);
  q << 0.05, 0.02, -0.04, 3, -1, 2;
  const VertexJacobians vj = vertexJacobians(m, p, q, s_psi);
  Eigen::Matrix<double, 3, 4> M0;
  M0 << m.base_pose.R, m.base_pose.t;
  M0 = m.camera.K * M0;
  const Eigen::VectorXd s = pdmInstance(m.pdm, p, q, s_psi);
  const Eigen::MatrixXd psi = poseBasis(m.pdm.s0, s_psi);
  const int v = m.pdm.vertexCount();
  for (int k = 0; k < v; ++k) {
    const Eigen::Vector3d Xi = M0 * Eigen::Vector4d(s[k], s[v + k], s[2 * v + k], 1);
    auto check = [&](const Eigen::MatrixXd& basis, int col, double dx, double dy) {
      const Eigen::Vector3d xi =
          M0.leftCols<3>() *
          Eigen::Vector3d(basis(k, col), basis(v + k, col), basis(2 * v + k, col));
      EXPECT_NEAR(dx, (xi[0] * Xi[2] - Xi[0] * xi[2]) / (Xi[2] * Xi[2]), 1e-9);
      EXPECT_NEAR(dy, (xi[1] * Xi[2] - Xi[1] * xi[2]) / (Xi[2] * Xi[2]), 1e-9);
    };
    for (int i = 0; i < m.pdm.modeCount(); ++i)
      check(m.pdm.phi, i, vj.dp(2 * k, i), vj.dp(2 * k + 1, i));
    for (int j = 0; j < 6; ++j) check(psi, j, vj.dq(2 * k, j), vj.dq(2 * k + 1, j));
  }
}

}  // namespace
}  // namespace aam25d
