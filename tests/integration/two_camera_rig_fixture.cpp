#include "two_camera_rig_fixture.h"

#include <Eigen/Geometry>

namespace aam25d::test {

Rig twoCameraRig() {
  Rig rig;
  for (int c = 0; c < 2; ++c) {
    Camera cam;
    cam.K << 800, 0, 160, 0, 800, 120, 0, 0, 1;
    cam.width = 320;
    cam.height = 240;
    rig.cameras.push_back(cam);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(-0.2 * c, Eigen::Vector3d::UnitY()).toRotationMatrix();
    rig.poses.push_back({R, -R * Eigen::Vector3d(120.0 * c, 0, 0)});
  }
  rig.camera_rms = {0, 0};
  return rig;
}

}  // namespace aam25d::test
