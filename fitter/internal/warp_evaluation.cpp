#include "fitter/internal/warp_evaluation.h"

#include <algorithm>

#include "common/warp.h"
#include "common/warp_jacobian.h"

namespace aam25d {

WarpEvaluation evaluateWarp25d(const FitModel& fm, const cv::Mat& features, const FitState& st,
                               double max_outside) {
  const Model& model = fm.model();
  WarpEvaluation ev;
  ev.image_width = features.cols;
  ev.image_height = features.rows;
  if (!st.p.allFinite() || !st.offset.R.allFinite() || !st.offset.t.allFinite()) {
    ev.failure = "the parameters became non-finite";
    return ev;
  }
  ev.offset = st.offset;
  const Eigen::VectorXd s = posedInstance(model, st.p, st.offset);
  const int v = model.pdm.vertexCount();
  for (int k = 0; k < v; ++k) {
    const Eigen::Vector3d Xc = model.base_pose.apply(Eigen::Vector3d(s[k], s[v + k], s[2 * v + k]));
    ev.depths.push_back(Xc.z());
    if (!(Xc.z() > 1.0)) {
      ev.failure = "the face mesh moved behind the camera";
      return ev;
    }
  }
  ev.vertices = projectedShape(model, s);
  ev.positions = warpPositions(fm.frame(), ev.vertices);
  int outside = 0;
  ev.warped = sampleBilinear(features, ev.positions, &outside);
  fm.whiten(&ev.warped);
  if (outside > max_outside * fm.pixelCount())
    ev.failure = "the face mesh left the image (" +
                 std::to_string(100 * outside / std::max(1, fm.pixelCount())) + " % outside)";
  return ev;
}

}  // namespace aam25d
