#include "builder/model_plausibility.h"

#include <cmath>
#include <cstdio>

#include "common/pdm.h"

namespace aam25d {

std::string implausibleFaceReason(const Model& model) {
  char buf[200];
  const double depth = model.base_pose.t.z();
  if (!(depth > 50.0 && depth < 20000.0)) {
    std::snprintf(buf, sizeof buf,
                  "the mean face lies %.0f mm from the camera: the 3D reconstruction is "
                  "degenerate (views without enough depth information?)",
                  depth);
    return buf;
  }
  const double ipd = interPupillaryDistance(model);
  if (std::isfinite(ipd) && !(ipd > 30.0 && ipd < 120.0)) {
    std::snprintf(buf, sizeof buf,
                  "the mean face's inter-pupillary distance is %.1f mm: the 3D reconstruction "
                  "is degenerate",
                  ipd);
    return buf;
  }
  return "";
}

}  // namespace aam25d
