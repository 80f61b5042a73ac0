#include "fitter/internal/warp_evaluation.h"

#include <algorithm>
#include <numeric>

#include "common/error.h"
#include "common/warp.h"
#include "common/warp_jacobian.h"
#include "fitter/internal/parallel.h"

namespace aam25d {

WarpEvaluation evaluateWarp25d(const FitModel& fm, const cv::Mat& features, const FitState& st,
                               double max_outside, int threads) {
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
  // Positions and samples piece by piece, each piece on its thread while in its cache. What the
  // pieces would refuse is refused here, outside the threads (an exception must not leave them).
  if (features.depth() != CV_32F) throw Error("evaluateWarp25d: the feature image is not float");
  const int n = fm.pixelCount();
  ev.positions.resize(2, n);
  ev.warped.resize(static_cast<Eigen::Index>(n) * features.channels());
  std::vector<int> outside_of(chunkCount(threads, n), 0);
  parallelChunks(threads, n, [&](int chunk, int begin, int end) {
    warpPositionsInto(fm.frame(), ev.vertices, begin, end, &ev.positions);
    outside_of[chunk] = sampleBilinearInto(features, ev.positions, begin, end, &ev.warped);
    if (fm.whitened())  // this piece's samples in every channel
      for (int c = 0; c < features.channels(); ++c) {
        const Eigen::Index at = static_cast<Eigen::Index>(c) * n + begin;
        ev.warped.segment(at, end - begin).array() *=
            fm.sampleScale().segment(at, end - begin).array();
      }
  });
  const int outside = std::accumulate(outside_of.begin(), outside_of.end(), 0);
  if (outside > max_outside * fm.pixelCount())
    ev.failure = "the face mesh left the image (" +
                 std::to_string(100 * outside / std::max(1, fm.pixelCount())) + " % outside)";
  return ev;
}

}  // namespace aam25d
