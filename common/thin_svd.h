#pragma once
// The thin singular value decomposition of a dense matrix, instantiated in one place: Eigen's
// SVD templates take g++ 12 minutes per translation unit at -O2/-O3 (four files that each used
// BDCSVD were a quarter of the build), so every user calls this instead.

#include <Eigen/Core>

namespace aam25d {

struct ThinSvd {
  Eigen::MatrixXd u;                // m x min(m, n) left singular vectors, orthonormal columns
  Eigen::VectorXd singular_values;  // min(m, n), decreasing, >= 0
};

// a = U diag(s) V^T (V is not computed). Any shape, including m < n.
ThinSvd thinSvd(const Eigen::MatrixXd& a);

// The singular values alone (cheaper: no vectors).
Eigen::VectorXd singularValues(const Eigen::MatrixXd& a);

}  // namespace aam25d
