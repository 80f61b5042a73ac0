#include "builder/shape_pca.h"

#include <Eigen/Dense>

#include "common/error.h"
#include "common/thin_svd.h"

namespace aam25d {

ShapePcaResult shapePca(const std::vector<Points3>& aligned, const ShapePcaOptions& options) {
  if (aligned.size() < 2) throw Error("shape PCA needs at least two shapes");
  if (!(options.variance_fraction > 0 && options.variance_fraction <= 1))
    throw Error("the shape variance fraction must lie in (0, 1]");
  const Eigen::Index n = static_cast<Eigen::Index>(aligned.size());
  const Eigen::Index dim = 3 * aligned[0].cols();
  Eigen::MatrixXd X(dim, n);
  for (Eigen::Index i = 0; i < n; ++i) X.col(i) = pointsToShape(aligned[i]);
  const Eigen::VectorXd mean = X.rowwise().mean();
  X.colwise() -= mean;

  // Thin SVD of the centred data (3v x N): the left singular vectors are the modes, and the
  // sample variances are sigma^2 / (N - 1). Works for N < 3v as well as N > 3v.
  const ThinSvd svd = thinSvd(X);
  const Eigen::VectorXd variances = svd.singular_values.array().square() / double(n - 1);
  const double total = variances.sum();
  ShapePcaResult result;
  result.total_variance = total;
  Eigen::Index keep = 0;
  double kept = 0;
  const Eigen::Index limit = options.max_modes >= 0
                                 ? std::min<Eigen::Index>(options.max_modes, variances.size())
                                 : variances.size();
  while (keep < limit && (total <= 0 || kept / total < options.variance_fraction - 1e-12) &&
         variances[keep] > 1e-12 * std::max(total, 1e-300)) {
    kept += variances[keep];
    ++keep;
  }
  result.model.s0 = mean;
  result.model.phi = svd.u.leftCols(keep);
  result.model.variances = variances.head(keep);
  // Fix each mode's sign so the output is deterministic (largest component positive).
  for (Eigen::Index k = 0; k < keep; ++k) {
    Eigen::Index idx;
    result.model.phi.col(k).cwiseAbs().maxCoeff(&idx);
    if (result.model.phi(idx, k) < 0) result.model.phi.col(k) *= -1;
  }
  result.variance_kept = total > 0 ? kept / total : 1.0;
  return result;
}

}  // namespace aam25d
