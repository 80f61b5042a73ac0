#pragma once
// The contour slide (common/contour_slide.h) inside the builder's Ceres landmark residuals: the
// PDM-frame point X of a contour vertex moves to its silhouette for the pose (angle-axis w,
// translation t; PDM frame -> camera), whose camera centre in the PDM frame is R(w)^T (-t).
#include <ceres/rotation.h>

#include "common/contour_slide.h"

namespace aam25d {

template <typename T>
void slideContourVertex(const ContourCurve* curve, const T* w, const T* t, T* X) {
  if (!curve) return;
  const T minus_w[3] = {-w[0], -w[1], -w[2]}, minus_t[3] = {-t[0], -t[1], -t[2]};
  T camera[3], shift[3];
  ceres::AngleAxisRotatePoint(minus_w, minus_t, camera);
  contourShiftOf(*curve, camera, shift);
  for (int r = 0; r < 3; ++r) X[r] += shift[r];
}

// Per vertex of a v-vertex shape, its curve among `curves`, or null.
inline std::vector<const ContourCurve*> curvesByVertex(const std::vector<ContourCurve>& curves,
                                                       int v) {
  std::vector<const ContourCurve*> out(v, nullptr);
  for (const ContourCurve& c : curves)
    if (c.vertex >= 0 && c.vertex < v) out[c.vertex] = &c;
  return out;
}

}  // namespace aam25d
