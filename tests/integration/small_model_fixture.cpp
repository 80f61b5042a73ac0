#include "small_model_fixture.h"

#include <Eigen/Core>

namespace aam25d::test {

Model smallShapeModel() {
  Model m;
  m.tool_version = "test";
  m.created = "2026-12-15T00:00:00Z";
  m.landmark_scheme = "custom3";
  m.landmark_count = 3;
  m.training_shapes = 2;
  m.shape_variance_kept = 1.0;
  m.camera.K << 900, 0, 320, 0, 900, 240, 0, 0, 1;
  m.camera.width = 640;
  m.camera.height = 480;
  m.base_pose.t = Eigen::Vector3d(0, 0, 500);
  m.pdm.s0.resize(9);  // three points (0,0,0), (30,0,0), (0,40,0)
  m.pdm.s0 << 0, 30, 0, 0, 0, 40, 0, 0, 0;
  m.pdm.phi = Eigen::MatrixXd::Identity(9, 1);
  m.pdm.variances = Eigen::VectorXd::Constant(1, 4.0);
  m.triangles = {{0, 1, 2}};
  return m;
}

}  // namespace aam25d::test
