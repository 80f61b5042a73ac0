#include "common/contour_slide.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "common/model_summary.h"
#include "common/shape.h"

namespace aam25d {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A 68-point face in the iBUG layout's roles, camera at -z (base pose: 600 mm in front): the
// jaw (0-16) a U from ear to ear, 50 mm further back at the ears than at the chin, the other
// points spread over the front with the nose (27-35) on the midline.
Model syntheticFace() {
  Points3 P(3, 68);
  for (int i = 0; i < 17; ++i) {
    const double a = (-90 + i * 180.0 / 16) * kPi / 180;
    P.col(i) << 65 * std::sin(a), 70 * std::cos(a), 50 * std::abs(std::sin(a));
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 17; i < 68; ++i) {
    const double x = (i >= 27 && i <= 35) ? 0.5 * u(rng) : 45 * u(rng);
    const double y = 10 + 35 * u(rng);
    P.col(i) << x, y, 0.004 * x * x - 15 * (i >= 27 && i <= 35);
  }
  Model m;
  m.landmark_scheme = "ibug68";
  m.landmark_count = 68;
  m.pdm.s0 = pointsToShape(P);
  m.pdm.phi.resize(3 * 68, 0);
  m.base_pose.t = Eigen::Vector3d(0, 0, 600);
  return m;
}

Eigen::Vector3d vertexOf(const Model& m, int k) {
  const int v = m.pdm.vertexCount();
  return {m.pdm.s0[k], m.pdm.s0[v + k], m.pdm.s0[2 * v + k]};
}

TEST(ContourSlide, CurvesPassThroughTheirVerticesAsTheBasePoseSilhouette) {
  const Model m = syntheticFace();
  const std::vector<ContourCurve> curves = contourCurvesOf(m);
  const Eigen::Vector3d camera = cameraCentreInPdm(m);
  EXPECT_LT((camera - Eigen::Vector3d(0, 0, -600)).norm(), 1e-9);
  std::vector<int> vertices;
  for (const ContourCurve& c : curves) {
    vertices.push_back(c.vertex);
    EXPECT_LT((curvePoint(c, c.base_angle) - vertexOf(m, c.vertex)).norm(), 1e-9);
    EXPECT_NEAR(silhouetteAngle(c, camera), c.base_angle, 1e-9);
    // Outward away from the midline, forward toward the camera (the synthetic face's thinnest
    // axis tilts with its jaw), the front ahead of the vertex.
    EXPECT_GT(c.outward.dot(vertexOf(m, c.vertex) - Eigen::Vector3d(0, 0, 0)), 0);
    EXPECT_GT(c.forward.dot(camera.normalized()), 0.9);
    EXPECT_GT(c.depth, 0.2 * c.lateral - 1e-9);
    EXPECT_GT(c.lateral, 6.0);
  }
  // Every jaw point but the chin's (within a tenth of the half-width of the midline) slides.
  const std::vector<int> expected = {0, 1, 2, 3, 4, 5, 6, 7, 9, 10, 11, 12, 13, 14, 15, 16};
  EXPECT_EQ(vertices, expected);

  Model unknown = m;
  unknown.landmark_scheme = "custom";
  EXPECT_TRUE(contourCurvesOf(unknown).empty());

  // aam25d-inspect --json lists them.
  Model sliding = m;
  sliding.contour_curves = curves;
  EXPECT_EQ(modelSummaryJson(sliding)["sliding_contour_vertices"].get<std::vector<int>>(),
            expected);
  EXPECT_TRUE(modelSummaryJson(m)["sliding_contour_vertices"].empty());
}

TEST(ContourSlide, SilhouetteAngleIsWhereTheRayGrazesTheCurve) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  ContourCurve c;
  c.vertex = 0;
  c.centre = Eigen::Vector3d(0, 20, 10);
  c.outward = Eigen::Vector3d(1, 0, 0);
  c.forward = Eigen::Vector3d(0, 0, -1);
  c.lateral = 60;
  c.depth = 45;
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const double yaw = 0.6 * u(rng);
    const Eigen::Vector3d camera =
        c.centre + Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                       Eigen::Vector3d(30 * u(rng), 40 * u(rng), -500 - 200 * u(rng));
    Eigen::RowVector3d d_angle;
    const double phi = silhouetteAngle(c, camera, &d_angle);
    if (phi >= kContourMaxForwardAngle || phi <= c.base_angle - kContourMaxBackwardAngle) continue;
    ++checked;
    // The curve's normal is perpendicular to the ray there.
    const Eigen::Vector3d n =
        std::cos(phi) / c.lateral * c.outward + std::sin(phi) / c.depth * c.forward;
    EXPECT_LT(std::abs(n.normalized().dot((curvePoint(c, phi) - camera).normalized())), 1e-9);
    // And its derivative is the finite differences'.
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3d h = Eigen::Vector3d::Zero();
      h[a] = 1e-4;
      const double numeric =
          (silhouetteAngle(c, camera + h) - silhouetteAngle(c, camera - h)) / (2 * h[a]);
      EXPECT_NEAR(d_angle[a], numeric, 1e-8 + 1e-5 * std::abs(numeric));
    }
  }
  EXPECT_GT(checked, 10);
}

TEST(ContourSlide, TheFarCheekSlidesTowardTheFrontUnderYaw) {
  const Model m = syntheticFace();
  Model sliding = m;
  sliding.contour_curves = contourCurvesOf(m);
  // The face turned 30 degrees about its vertical axis: the side turned away (its outward axis
  // now points away from the camera) slides forward, the other keeps its points.
  const RigidTransform turn{Eigen::AngleAxisd(30 * kPi / 180, Eigen::Vector3d::UnitY()).matrix(),
                            Eigen::Vector3d::Zero()};
  const std::vector<ContourShift> shifts = contourShifts(sliding, turn);
  ASSERT_EQ(shifts.size(), sliding.contour_curves.size());
  const Eigen::Vector3d camera_in_face = turn.inverse().apply(cameraCentreInPdm(m));
  int far = 0;
  for (size_t i = 0; i < shifts.size(); ++i) {
    const ContourCurve& c = sliding.contour_curves[i];
    const bool turned_away = c.outward.dot(camera_in_face - c.centre) < 0;
    if (turned_away) {
      ++far;
      EXPECT_GT(shifts[i].shift.dot(c.forward), 1.0) << "vertex " << c.vertex;
    } else {
      EXPECT_LT(shifts[i].shift.norm(), 1e-9) << "vertex " << c.vertex;
    }
  }
  EXPECT_GE(far, 6);
}

}  // namespace
}  // namespace aam25d
