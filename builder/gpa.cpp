#include "builder/gpa.h"

#include <Eigen/Dense>

#include "common/error.h"

namespace aam25d {

namespace {

Eigen::Vector3d centroid(const Points3& P) { return P.rowwise().mean(); }

double centroidSize(const Points3& centred) { return std::sqrt(centred.squaredNorm()); }

}  // namespace

Eigen::Matrix3d nearestRotation(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  return svd.matrixU() * S * svd.matrixV().transpose();
}

Eigen::Matrix3d optimalRotation(const Points3& source, const Points3& target) {
  // Kabsch: the rotation nearest to the cross-covariance.
  return nearestRotation(target * source.transpose());
}

Points3 alignSimilarity(const Points3& source, const Points3& target) {
  const Eigen::Vector3d cs = centroid(source), ct = centroid(target);
  const Points3 s = source.colwise() - cs, t = target.colwise() - ct;
  const Eigen::Matrix3d R = optimalRotation(s, t);
  const double scale = (t.cwiseProduct(R * s)).sum() / s.squaredNorm();
  return (scale * (R * s)).colwise() + ct;
}

GpaResult generalisedProcrustes(const std::vector<Points3>& shapes, const GpaOptions& options) {
  if (shapes.size() < 2) throw Error("GPA needs at least two shapes");
  const Eigen::Index v = shapes[0].cols();
  for (const Points3& s : shapes)
    if (s.cols() != v) throw Error("GPA: shapes have different vertex counts");

  // Centre and scale every shape to unit centroid size; remember what was removed.
  const size_t n = shapes.size();
  std::vector<Points3> unit(n);
  std::vector<Eigen::Vector3d> centres(n);
  std::vector<double> sizes(n);
  double mean_size = 0;
  for (size_t i = 0; i < n; ++i) {
    centres[i] = centroid(shapes[i]);
    const Points3 c = shapes[i].colwise() - centres[i];
    sizes[i] = centroidSize(c);
    if (!(sizes[i] > 0)) throw Error("GPA: shape " + std::to_string(i + 1) + " is degenerate");
    unit[i] = c / sizes[i];
    mean_size += sizes[i] / n;
  }

  GpaResult result;
  Points3 mean = unit[0];
  std::vector<Eigen::Matrix3d> rotations(n, Eigen::Matrix3d::Identity());
  for (int it = 0; it < options.max_iterations; ++it) {
    Points3 next = Points3::Zero(3, v);
    for (size_t i = 0; i < n; ++i) {
      rotations[i] = optimalRotation(unit[i], mean);  // maps shape i onto the mean
      next += rotations[i] * unit[i];
    }
    next /= static_cast<double>(n);
    // Keep the mean at unit size and in the frame of the previous estimate so it cannot drift.
    next /= centroidSize(next);
    next = optimalRotation(next, mean) * next;
    const double change = (next - mean).squaredNorm();
    mean = next;
    result.iterations = it + 1;
    if (change < options.tolerance) break;
  }

  // Final alignment to the converged mean, then back to millimetres at the mean size.
  result.mean = mean * mean_size;
  result.aligned.resize(n);
  result.poses.resize(n);
  result.scales.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Matrix3d R = optimalRotation(unit[i], mean);
    result.aligned[i] = R * unit[i] * mean_size;
    // shape_i = centre_i + size_i * unit_i = centre_i + (size_i / mean_size) * R^T aligned_i
    result.poses[i] = {R.transpose(), centres[i]};
    result.scales[i] = sizes[i] / mean_size;
  }
  return result;
}

}  // namespace aam25d
