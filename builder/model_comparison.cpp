#include "builder/model_comparison.h"

#include <Eigen/Dense>
#include <cmath>

#include "builder/gpa.h"
#include "common/error.h"
#include "common/shape.h"
#include "common/thin_svd.h"

namespace aam25d {

namespace {

// Orthonormal basis of the similarity tangent space at a centred mean: 3 translations,
// 3 infinitesimal rotations, 1 scale.
Eigen::MatrixXd similarityTangent(const Points3& mean) {
  const Eigen::Index v = mean.cols();
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(3 * v, 7);
  for (int a = 0; a < 3; ++a) T.block(a * v, a, v, 1).setOnes();
  for (int a = 0; a < 3; ++a) {
    Points3 rotated(3, v);
    for (Eigen::Index i = 0; i < v; ++i)
      rotated.col(i) = Eigen::Vector3d::Unit(a).cross(Eigen::Vector3d(mean.col(i)));
    T.col(3 + a) = pointsToShape(rotated);
  }
  T.col(6) = pointsToShape(mean);
  return Eigen::HouseholderQR<Eigen::MatrixXd>(T).householderQ() *
         Eigen::MatrixXd::Identity(3 * v, 7);
}

Eigen::MatrixXd orthonormalColumns(const Eigen::MatrixXd& M) { return thinSvd(M).u; }

}  // namespace

ShapeModelComparison compareShapeModels(const ShapeModel& recovered,
                                        const Eigen::VectorXd& true_mean,
                                        const Eigen::MatrixXd& true_modes) {
  if (true_mean.size() != recovered.s0.size() || true_modes.rows() != true_mean.size())
    throw Error("compareShapeModels: the models have different landmark counts");
  const Points3 rec = shapeToPoints(recovered.s0);
  const Points3 truth = shapeToPoints(true_mean);
  const Points3 aligned = alignSimilarity(truth, rec);
  ShapeModelComparison out;
  out.mean_rms_mm = std::sqrt((aligned - rec).squaredNorm() / rec.cols());

  // Rotate the true modes into the recovered frame (the rotation of the similarity alignment).
  const Points3 tc = truth.colwise() - truth.rowwise().mean();
  const Points3 rc = rec.colwise() - rec.rowwise().mean();
  const Eigen::Matrix3d R = optimalRotation(tc, rc);
  const Eigen::Index k = std::min<Eigen::Index>(true_modes.cols(), recovered.phi.cols());
  if (k == 0) return out;
  Eigen::MatrixXd modes(true_modes.rows(), true_modes.cols());
  for (Eigen::Index j = 0; j < true_modes.cols(); ++j)
    modes.col(j) = pointsToShape(R * shapeToPoints(true_modes.col(j)));
  const Eigen::MatrixXd S = similarityTangent(rc);
  modes -= S * (S.transpose() * modes);
  const Eigen::MatrixXd Qt = orthonormalColumns(modes);
  const Eigen::MatrixXd Qr = orthonormalColumns(recovered.phi.leftCols(k));
  const Eigen::VectorXd cosines = singularValues(Qt.transpose() * Qr);
  for (Eigen::Index i = 0; i < k; ++i) {
    const double c = std::clamp(cosines[i], -1.0, 1.0);
    out.principal_angles_deg.push_back(std::acos(c) * 180.0 / M_PI);
  }
  std::sort(out.principal_angles_deg.begin(), out.principal_angles_deg.end());
  return out;
}

}  // namespace aam25d
