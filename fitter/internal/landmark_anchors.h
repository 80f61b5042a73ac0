#pragma once
// Landmark anchors (LandmarkAnchors, fitter/types.h): a landmark detector's points as Gaussian
// observations of the model vertices they mark. Weighed like the MAP priors
// (fitter/internal/parameter_prior.h), the objective becomes
//   ||E||^2 + w sigma^2 (p' Lp^-1 p + lambda' La^-1 lambda + sum_i ||x_(k_i) - d_i||^2 / sd^2):
// the points a detector places well (eye and mouth corners) stay near it while the appearance
// places the rest. aam25d-fit --anchors SD uses dlib's points (off by default: on IMM's unseen
// persons anchors at dlib's own error, 0.03 of the eye-corner distance, bring the 10 shared
// points within 7.5 px on 96.7 % of the images instead of 91.7 %, but the 58 points on 73.9 %
// instead of 75.0 %, and the seen persons on 91.7 % instead of 93.3 %).
#include <Eigen/Core>
#include <vector>

#include "fitter/types.h"

namespace aam25d {

class AnchorTerm {
 public:
  AnchorTerm() = default;  // inactive
  // `scale` is w sigma^2 of the fit's prior (0: inactive). Throws Error for a vertex out of
  // range, a point count that differs from the vertex count, or a non-positive sd.
  AnchorTerm(const LandmarkAnchors& anchors, double scale, int vertex_count);

  bool active() const { return active_; }

  // The Gauss-Newton terms of the anchors at the projected vertices `vertices` (image pixels)
  // with V = d(x_k, y_k)/d(parameters) in rows 2k, 2k+1 (the parameters' first V.cols() rows of
  // the system): H += c V_k' V_k, b += c V_k' (d_k - x_k), c = scale / sd^2.
  void add(const std::vector<Eigen::Vector2d>& vertices, const Eigen::MatrixXd& V,
           Eigen::MatrixXd* H, Eigen::VectorXd* b) const;

  // The anchors' part of the objective at `vertices`: c sum ||x_k - d_k||^2.
  double cost(const std::vector<Eigen::Vector2d>& vertices) const;

 private:
  bool active_ = false;
  LandmarkAnchors anchors_;
  double weight_ = 0;  // c
};

}  // namespace aam25d
