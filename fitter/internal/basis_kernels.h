#pragma once
// The per-iteration products with the appearance basis, row by row over a row-major float
// basis: what every 2.5D and 2D iteration streams the most data for. On a CPU with AVX2 and FMA
// (common/cpu_features.h) hand-vectorised: one load of each row serves both products, and both
// reduce in 8-lane registers. Elsewhere, Eigen's products.
// The two paths agree to float rounding (their sums run in another order).

namespace aam25d {

// For the `rows` rows of the m-column basis starting at `basis` (row stride m):
//   appearance[i] = mean[i] + basis.row(i) . lambda
//   projection   += sum_i warped[i] basis.row(i)      (m entries, accumulated into)
// `lambda` and `projection` hold m floats.
void appearanceAndProjectionRows(const float* basis, int rows, int m, const float* mean,
                                 const float* lambda, const float* warped, float* appearance,
                                 float* projection);

// appearance[i] = mean[i] + basis.row(i) . lambda over the same rows (mean null: zero), e.g.
// the ESFA coupling's contraction with (1, lambda) (FitModel::vertexCoupling).
void appearanceRows(const float* basis, int rows, int m, const float* mean, const float* lambda,
                    float* appearance);

// The portable path alone (what a CPU without AVX2 runs): for the tests' comparison.
void appearanceAndProjectionRowsPortable(const float* basis, int rows, int m, const float* mean,
                                         const float* lambda, const float* warped,
                                         float* appearance, float* projection);

}  // namespace aam25d
