#include "fitter/internal/landmark_anchors.h"

#include <cmath>
#include <string>

#include "common/error.h"

namespace aam25d {

AnchorTerm::AnchorTerm(const LandmarkAnchors& anchors, double scale, int vertex_count)
    : anchors_(anchors) {
  if (anchors.empty()) return;
  if (anchors.points.size() != anchors.vertices.size())
    throw Error("landmark anchors: " + std::to_string(anchors.points.size()) + " points for " +
                std::to_string(anchors.vertices.size()) + " vertices");
  for (int k : anchors.vertices)
    if (k < 0 || k >= vertex_count)
      throw Error("landmark anchors: vertex " + std::to_string(k) + " of a model with " +
                  std::to_string(vertex_count));
  for (const Eigen::Vector2d& d : anchors.points)
    if (!d.allFinite()) throw Error("landmark anchors: a point is not finite");
  if (!(anchors.sd_px > 0 && std::isfinite(anchors.sd_px)))
    throw Error("landmark anchors: the standard deviation must be positive");
  weight_ = scale / (anchors.sd_px * anchors.sd_px);
  active_ = weight_ > 0;
}

void AnchorTerm::add(const std::vector<Eigen::Vector2d>& vertices, const Eigen::MatrixXd& V,
                     Eigen::MatrixXd* H, Eigen::VectorXd* b) const {
  if (!active_) return;
  const Eigen::Index P = V.cols();
  for (size_t i = 0; i < anchors_.vertices.size(); ++i) {
    const int k = anchors_.vertices[i];
    const auto Vk = V.middleRows(2 * k, 2);
    H->topLeftCorner(P, P).noalias() += weight_ * Vk.transpose() * Vk;
    b->head(P).noalias() += weight_ * Vk.transpose() * (anchors_.points[i] - vertices[k]);
  }
}

double AnchorTerm::cost(const std::vector<Eigen::Vector2d>& vertices) const {
  double sum = 0;
  for (size_t i = 0; i < anchors_.vertices.size(); ++i)
    sum += (vertices[anchors_.vertices[i]] - anchors_.points[i]).squaredNorm();
  return weight_ * sum;
}

}  // namespace aam25d
