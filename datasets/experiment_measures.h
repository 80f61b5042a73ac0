#pragma once
// The measures of the paper's experiments (section 6), once for the tests, the benchmark and
// the experiment drivers:
//   eqs. 48-49  a start perturbed off the ground truth: each shape and appearance parameter
//               moved by k times its standard deviation times a standard normal draw;
//   eq. 50      the 3D shape error: the RMS over the vertices of the distance between two 3D
//               shapes in the same frame (mm), no alignment.
#include <Eigen/Core>

namespace aam25d {

// Adds k * sigma[i] * z_i to each entry of `p` (eq. 48), then to each of `lambda` (eq. 49), the
// z_i from `standard_normal()` in that order, one per sigma entry (a sigma of 0 still draws).
// The sigmas may be shorter than the parameter vectors: the entries past them stay as they
// are. The caller owns the draws (its generator and distribution), so a sequence it shares
// with other draws stays as it was.
template <class StandardNormal>
void perturbParameters(double k, const Eigen::VectorXd& sigma_p,
                       const Eigen::VectorXd& sigma_lambda, StandardNormal&& standard_normal,
                       Eigen::VectorXd* p, Eigen::VectorXd* lambda) {
  for (Eigen::Index i = 0; i < sigma_p.size(); ++i) (*p)[i] += k * sigma_p[i] * standard_normal();
  for (Eigen::Index i = 0; i < sigma_lambda.size(); ++i)
    (*lambda)[i] += k * sigma_lambda[i] * standard_normal();
}

// sqrt of each variance: the sigmas of eqs. 48-49 from a model's variances.
Eigen::VectorXd standardDeviations(const Eigen::VectorXd& variances);

// Eq. 50 for two 3 x v shapes (throws Error when their sizes differ or they are empty).
double shapeRms3d(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b);

}  // namespace aam25d
