#include "builder/nrsfm.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "builder/gpa.h"
#include "builder/shape_pca.h"
#include "common/error.h"
#include "common/thin_svd.h"

namespace aam25d {

namespace {

using ProjectionRows = Eigen::Matrix<double, 2, 3>;  // G_f = c_f * (first two rows of R_f)

constexpr double kNrsfmTwoPi = 6.283185307179586;

// The posterior N(mu, sigma) of one frame's coefficients z_f, and the moments of z~ = [1; z]
// that the M-step needs.
struct ZPosterior {
  Eigen::VectorXd mu;
  Eigen::MatrixXd sigma;

  Eigen::VectorXd mean1() const {
    Eigen::VectorXd m(mu.size() + 1);
    m << 1, mu;
    return m;
  }
  Eigen::MatrixXd second1() const {  // E[z~ z~^T]
    const Eigen::Index k = mu.size();
    Eigen::MatrixXd e(k + 1, k + 1);
    e(0, 0) = 1;
    e.block(1, 0, k, 1) = mu;
    e.block(0, 1, 1, k) = mu.transpose();
    e.block(1, 1, k, k) = sigma + mu * mu.transpose();
    return e;
  }
};

}  // namespace

// Fewer frames than 2K + 2 leave the basis (3 (K + 1) unknowns per point, two equations per
// point and frame) undetermined; six is the least for the rigid metric upgrade (6 unknowns).
int nrsfmMinimumFrames(int modes) { return std::max(2 * modes + 2, 6); }

namespace {

void validateFrames(const std::vector<std::vector<Eigen::Vector2d>>& frames,
                    const NrsfmOptions& options) {
  if (options.modes < 0) throw Error("NRSfM: the number of modes must not be negative");
  if (options.max_iterations < 0) throw Error("NRSfM: max_iterations must not be negative");
  if (!(options.tolerance >= 0)) throw Error("NRSfM: the tolerance must not be negative");
  const size_t needed = static_cast<size_t>(nrsfmMinimumFrames(options.modes));
  if (frames.size() < needed)
    throw Error("NRSfM: too few frames (" + std::to_string(frames.size()) + "; " +
                std::to_string(options.modes) + " modes need at least " + std::to_string(needed) +
                ")");
  const size_t v = frames[0].size();
  if (v < 6)
    throw Error("NRSfM: too few points (" + std::to_string(v) + " per frame; at least 6 needed)");
  for (size_t f = 0; f < frames.size(); ++f) {
    if (frames[f].size() != v)
      throw Error("NRSfM: frames have different point counts (frame " + std::to_string(f + 1) +
                  " has " + std::to_string(frames[f].size()) + ", frame 1 has " +
                  std::to_string(v) + ")");
    for (size_t i = 0; i < v; ++i)
      if (!frames[f][i].allFinite())
        throw Error("NRSfM: point " + std::to_string(i + 1) + " of frame " + std::to_string(f + 1) +
                    " is not finite");
  }
}

// E-step: the posterior of every z_f given the basis B = [S-bar, V_1..V_K], cameras and sigma^2.
// Returns the negative log-likelihood of the data with z marginalised (x_f ~ N(G_f S-bar,
// M_f M_f^T + sigma^2 I)), through Woodbury so only K x K matrices are factorised.
double nrsfmEStep(const std::vector<Eigen::Matrix2Xd>& x, const std::vector<ProjectionRows>& G,
                  const std::vector<Points3>& B, double s2, std::vector<ZPosterior>& post) {
  const Eigen::Index K = static_cast<Eigen::Index>(B.size()) - 1;
  const double v = static_cast<double>(x[0].cols());
  double nll = 0;
  std::vector<Eigen::Matrix2Xd> gv(K);
  for (size_t f = 0; f < x.size(); ++f) {
    const Eigen::Matrix2Xd r = x[f] - G[f] * B[0];
    for (Eigen::Index k = 0; k < K; ++k) gv[k] = G[f] * B[k + 1];
    Eigen::MatrixXd P = Eigen::MatrixXd::Identity(K, K);  // posterior precision
    Eigen::VectorXd Mtr(K);
    for (Eigen::Index k = 0; k < K; ++k) {
      Mtr[k] = gv[k].cwiseProduct(r).sum();
      for (Eigen::Index l = 0; l <= k; ++l)
        P(k, l) = P(l, k) = (k == l ? 1.0 : 0.0) + gv[k].cwiseProduct(gv[l]).sum() / s2;
    }
    double logdet = 0, quad = r.squaredNorm() / s2;
    if (K > 0) {
      const Eigen::LLT<Eigen::MatrixXd> llt(P);
      post[f].sigma = llt.solve(Eigen::MatrixXd::Identity(K, K));
      post[f].mu = post[f].sigma * Mtr / s2;
      logdet = 2 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
      quad -= post[f].mu.dot(P * post[f].mu);
    } else {
      post[f].mu.resize(0);
      post[f].sigma.resize(0, 0);
    }
    nll += v * std::log(kNrsfmTwoPi * s2) + 0.5 * logdet + 0.5 * quad;
  }
  return nll;
}

// M-step for the basis: with Y_f,i = B_i z~_f (B_i the 3 x (K+1) matrix of vertex i), the
// normal matrix sum_f E[z~ z~^T] (x) G_f^T G_f is the same for every vertex, so one
// factorisation solves all of them. The solution stays centred because the data are.
void nrsfmUpdateBasis(const std::vector<Eigen::Matrix2Xd>& x, const std::vector<ProjectionRows>& G,
                      const std::vector<ZPosterior>& post, std::vector<Points3>& B) {
  const Eigen::Index J = static_cast<Eigen::Index>(B.size());
  const Eigen::Index v = x[0].cols();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3 * J, 3 * J);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(3 * J, v);
  for (size_t f = 0; f < x.size(); ++f) {
    const Eigen::Matrix3d GtG = G[f].transpose() * G[f];
    const Eigen::MatrixXd Ez = post[f].second1();
    const Eigen::VectorXd m = post[f].mean1();
    for (Eigen::Index j = 0; j < J; ++j)
      for (Eigen::Index l = 0; l < J; ++l) A.block<3, 3>(3 * j, 3 * l) += Ez(j, l) * GtG;
    const Points3 Gtx = G[f].transpose() * x[f];
    for (Eigen::Index j = 0; j < J; ++j) rhs.middleRows(3 * j, 3) += m[j] * Gtx;
  }
  const Eigen::MatrixXd X = A.ldlt().solve(rhs);
  if (!X.allFinite())
    throw Error("NRSfM: the shape basis is undetermined (too little camera motion?)");
  for (Eigen::Index j = 0; j < J; ++j) B[j] = X.middleRows(3 * j, 3);
}

// The scaled-orthographic G = c P R (P the first two rows) minimising E||x - G Y||^2 given
// C = x E[Y]^T and EYY = E[Y Y^T]. With EYY = L L^T the cost is ||G L - C L^-T||^2 + const, a
// 6-residual least squares in (rotation, scale) solved by Gauss-Newton on R <- R exp([w]x).
// The start is the better of `G` and the unconstrained solution made scaled-orthographic. That
// projection alone is no minimiser: used (or refused when it raised the cost) on its own, it
// froze most cameras and left EM in a false optimum whose modes had absorbed rotations. Steps
// only ever lower the cost, so EM still never increases the likelihood.
ProjectionRows nrsfmBestCamera(const ProjectionRows& G, const ProjectionRows& C,
                               const Eigen::Matrix3d& EYY) {
  const Eigen::LLT<Eigen::Matrix3d> llt(EYY);
  const Eigen::Matrix3d L = llt.matrixL();
  const ProjectionRows D = L.triangularView<Eigen::Lower>().solve(C.transpose()).transpose();
  const auto cost = [&](const ProjectionRows& g) { return (g * L - D).squaredNorm(); };

  const ProjectionRows Gu = llt.solve(C.transpose()).transpose();
  ScaledOrthographic cam = nearestScaledOrthographic(G, Eigen::Vector2d::Zero());
  {
    ScaledOrthographic projected = nearestScaledOrthographic(Gu, Eigen::Vector2d::Zero());
    const Eigen::Matrix<double, 2, 3> PR = projected.R.topRows<2>();
    projected.scale = (PR * L).cwiseProduct(D).sum() / (PR * L).squaredNorm();
    if (projected.scale > 0 && projected.rows().allFinite() &&
        cost(projected.rows()) < cost(cam.rows()))
      cam = projected;
  }
  double best = cost(cam.rows());
  for (int it = 0; it < 10; ++it) {
    const Eigen::Matrix<double, 2, 3> PR = cam.R.topRows<2>();
    const ProjectionRows r = cam.scale * PR * L - D;
    Eigen::Matrix<double, 6, 4> J;
    for (int a = 0; a < 3; ++a) {
      Eigen::Matrix3d skew = Eigen::Matrix3d::Zero();  // [e_a]x
      skew((a + 2) % 3, (a + 1) % 3) = 1;
      skew((a + 1) % 3, (a + 2) % 3) = -1;
      const ProjectionRows d = cam.scale * PR * skew * L;
      J.col(a) = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(d.data());
    }
    const ProjectionRows ds = PR * L;
    J.col(3) = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(ds.data());
    const Eigen::Vector4d step =
        (J.transpose() * J)
            .ldlt()
            .solve(-J.transpose() * Eigen::Map<const Eigen::Matrix<double, 6, 1>>(r.data()));
    if (!step.allFinite()) break;
    ScaledOrthographic next = cam;
    const Eigen::Vector3d w = step.head<3>();
    if (w.norm() > 0)
      next.R = cam.R * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    next.scale += step[3];
    const double e = cost(next.rows());
    if (!(next.scale > 0) || !(e < best)) break;
    const double gain = best - e;
    cam = next;
    best = e;
    if (gain <= 1e-14 * (best + D.squaredNorm())) break;
  }
  return cam.rows();
}

// M-step for the cameras from the second moments of Y_f = B z~_f. Returns
// sum_f E||x_f - G_f Y_f||^2.
double nrsfmUpdateCameras(const std::vector<Eigen::Matrix2Xd>& x, const std::vector<Points3>& B,
                          const std::vector<ZPosterior>& post, std::vector<ProjectionRows>& G) {
  const size_t J = B.size();
  std::vector<std::vector<Eigen::Matrix3d>> BB(J, std::vector<Eigen::Matrix3d>(J));
  for (size_t j = 0; j < J; ++j)
    for (size_t l = 0; l < J; ++l) BB[j][l] = B[j] * B[l].transpose();
  double total = 0;
  for (size_t f = 0; f < x.size(); ++f) {
    const Eigen::MatrixXd Ez = post[f].second1();
    const Eigen::VectorXd m = post[f].mean1();
    Points3 Ey = m[0] * B[0];
    for (size_t j = 1; j < J; ++j) Ey += m[j] * B[j];
    Eigen::Matrix3d EYY = Eigen::Matrix3d::Zero();
    for (size_t j = 0; j < J; ++j)
      for (size_t l = 0; l < J; ++l) EYY += Ez(j, l) * BB[j][l];
    const ProjectionRows C = x[f] * Ey.transpose();
    G[f] = nrsfmBestCamera(G[f], C, EYY);
    total += std::max(0.0, x[f].squaredNorm() - 2 * G[f].cwiseProduct(C).sum() +
                               (G[f] * EYY * G[f].transpose()).trace());
  }
  return total;
}

// The symmetric-matrix coefficients of a^T L b in L's six unknowns (L00 L01 L02 L11 L12 L22).
Eigen::Matrix<double, 6, 1> nrsfmMetricRow(const Eigen::RowVector3d& a,
                                           const Eigen::RowVector3d& b) {
  Eigen::Matrix<double, 6, 1> r;
  r << a[0] * b[0], a[0] * b[1] + a[1] * b[0], a[0] * b[2] + a[2] * b[0], a[1] * b[1],
      a[1] * b[2] + a[2] * b[1], a[2] * b[2];
  return r;
}

// Tomasi-Kanade: rank-3 factorisation of the 2F x v centred measurements W = M S, then the
// metric upgrade Q (L = Q Q^T) that makes each frame's two rows of M Q orthogonal and of equal
// length. Returns the scaled-orthographic cameras nearest to M Q.
std::vector<ProjectionRows> tomasiKanadeCameras(const std::vector<Eigen::Matrix2Xd>& x) {
  const Eigen::Index F = static_cast<Eigen::Index>(x.size());
  const Eigen::Index v = x[0].cols();
  Eigen::MatrixXd W(2 * F, v);
  for (Eigen::Index f = 0; f < F; ++f) W.middleRows(2 * f, 2) = x[f];
  const ThinSvd svd = thinSvd(W);
  const Eigen::VectorXd& s = svd.singular_values;
  if (s.size() < 3 || !(s[2] > 1e-9 * s[0]))
    throw Error(
        "NRSfM: the 2D shapes do not span three dimensions (a planar or degenerate "
        "point set, or no camera motion)");
  const Eigen::MatrixXd M = svd.u.leftCols(3) * s.head(3).cwiseSqrt().asDiagonal();

  Eigen::Matrix<double, 6, 6> N = Eigen::Matrix<double, 6, 6>::Zero();
  for (Eigen::Index f = 0; f < F; ++f) {
    const Eigen::RowVector3d a = M.row(2 * f), b = M.row(2 * f + 1);
    const Eigen::Matrix<double, 6, 1> equal = nrsfmMetricRow(a, a) - nrsfmMetricRow(b, b);
    const Eigen::Matrix<double, 6, 1> orthogonal = nrsfmMetricRow(a, b);
    N += equal * equal.transpose() + orthogonal * orthogonal.transpose();
  }
  // The homogeneous least-squares solution (smallest eigenvector); its scale is arbitrary and
  // is fixed later by the basis fit, its sign by L being positive definite.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(N);
  const Eigen::Matrix<double, 6, 1> l = es.eigenvectors().col(0);
  Eigen::Matrix3d L;
  L << l[0], l[1], l[2], l[1], l[3], l[4], l[2], l[4], l[5];
  if (L.trace() < 0) L = -L;
  // Nearest positive definite L: noise and deformation can make an eigenvalue negative.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> el(L);
  const double top = el.eigenvalues().maxCoeff();
  if (!(top > 0)) throw Error("NRSfM: the metric upgrade failed (no camera motion?)");
  const Eigen::Vector3d lam = el.eigenvalues().cwiseMax(1e-6 * top);
  const Eigen::Matrix3d Q = el.eigenvectors() * lam.cwiseSqrt().asDiagonal();

  std::vector<ProjectionRows> G(F);
  for (Eigen::Index f = 0; f < F; ++f)
    G[f] = nearestScaledOrthographic(M.middleRows(2 * f, 2) * Q, Eigen::Vector2d::Zero()).rows();
  return G;
}

}  // namespace

NrsfmResult nrsfmEmPpca(const std::vector<std::vector<Eigen::Vector2d>>& frames,
                        const NrsfmOptions& options) {
  validateFrames(frames, options);
  const Eigen::Index F = static_cast<Eigen::Index>(frames.size());
  const Eigen::Index v = static_cast<Eigen::Index>(frames[0].size());
  const int K = options.modes;

  // Centred frames: translation drops out of the model.
  std::vector<Eigen::Matrix2Xd> x(F);
  std::vector<Eigen::Vector2d> centres(F);
  double data_power = 0;
  for (Eigen::Index f = 0; f < F; ++f) {
    x[f].resize(2, v);
    for (Eigen::Index i = 0; i < v; ++i) x[f].col(i) = frames[f][i];
    centres[f] = x[f].rowwise().mean();
    x[f].colwise() -= centres[f];
    data_power += x[f].squaredNorm();
  }
  const double dims = 2.0 * static_cast<double>(F * v);
  // sigma^2 is kept above this so noise-free data cannot make the likelihood singular.
  const double s2_floor = 1e-14 * data_power / dims + std::numeric_limits<double>::min();

  // Rigid start: factorisation cameras, then a few alternations of mean shape and cameras.
  std::vector<ProjectionRows> G = tomasiKanadeCameras(x);
  std::vector<Points3> B(1);
  std::vector<ZPosterior> post(F);
  for (ZPosterior& p : post) {
    p.mu.resize(0);
    p.sigma.resize(0, 0);
  }
  nrsfmUpdateBasis(x, G, post, B);
  double rigid_error = 0;
  for (int it = 0; it < 5; ++it) {
    rigid_error = nrsfmUpdateCameras(x, B, post, G);
    nrsfmUpdateBasis(x, G, post, B);
  }

  // Initial modes: the PCA of the rigid residuals back-projected through each camera's
  // pseudo-inverse (G^+ = P^T / c), scaled so that z ~ N(0, I) reproduces their spread.
  if (K > 0) {
    Eigen::MatrixXd D(3 * v, F);
    for (Eigen::Index f = 0; f < F; ++f) {
      const double c2 = G[f].row(0).squaredNorm();
      D.col(f) = pointsToShape(G[f].transpose() * (x[f] - G[f] * B[0]) / c2);
    }
    const ThinSvd dsvd = thinSvd(D);
    // A floor keeps a mode alive on residual-free data (a zero mode is a fixed point of EM).
    const double floor = 1e-3 * std::sqrt(B[0].squaredNorm() / static_cast<double>(v));
    for (int k = 0; k < K; ++k) {
      const double sk = k < dsvd.singular_values.size() ? dsvd.singular_values[k] : 0.0;
      const Eigen::VectorXd u = k < dsvd.u.cols() ? Eigen::VectorXd(dsvd.u.col(k))
                                                  : Eigen::VectorXd::Unit(3 * v, k % (3 * v));
      B.push_back(shapeToPoints(u) * std::max(sk / std::sqrt(double(F)), floor));
    }
  }
  double s2 = std::max(rigid_error / dims, s2_floor);

  NrsfmResult result;
  double previous = std::numeric_limits<double>::infinity();
  for (;;) {
    const double nll = nrsfmEStep(x, G, B, s2, post);
    // Relative to |nll|, but never to less than the data's dimension, so a likelihood near zero
    // (its sign depends on the units) cannot stall the test.
    if (std::abs(previous - nll) <= options.tolerance * std::max(std::abs(nll), dims)) break;
    if (result.iterations >= options.max_iterations) break;
    previous = nll;
    nrsfmUpdateBasis(x, G, post, B);
    s2 = std::max(nrsfmUpdateCameras(x, B, post, G) / dims, s2_floor);
    ++result.iterations;
  }

  // Gauge: orthography fixes neither a scale shared by cameras and shapes nor the object frame.
  // Make the cameras' mean scale 1 (shapes in input units at the mean scale) and their mean
  // (chordal) rotation the identity (a face then looks, on average, along the object's z axis).
  Eigen::Matrix3d rotation_sum = Eigen::Matrix3d::Zero();
  double scale_sum = 0;
  result.cameras.resize(F);
  for (Eigen::Index f = 0; f < F; ++f) {
    result.cameras[f] = nearestScaledOrthographic(G[f], centres[f]);
    rotation_sum += result.cameras[f].R;
    scale_sum += result.cameras[f].scale;
  }
  const double mean_scale = scale_sum / static_cast<double>(F);
  const Eigen::Matrix3d Rm = nearestRotation(rotation_sum);
  for (ScaledOrthographic& c : result.cameras) {
    c.R = c.R * Rm.transpose();
    c.scale /= mean_scale;
  }
  for (Points3& b : B) b = mean_scale * (Rm * b);

  result.mean = B[0];
  result.modes.assign(B.begin() + 1, B.end());
  result.noise_sd = std::sqrt(s2);
  double squared = 0;
  result.coefficients.resize(F);
  result.shapes.resize(F);
  for (Eigen::Index f = 0; f < F; ++f) {
    result.coefficients[f] = post[f].mu;
    Points3 shape = B[0];
    for (int k = 0; k < K; ++k) shape += post[f].mu[k] * B[k + 1];
    squared += (x[f] - result.cameras[f].rows() * shape).squaredNorm();
    result.shapes[f] = std::move(shape);
  }
  result.rms = std::sqrt(squared / static_cast<double>(F * v));
  return result;
}

ShapeModel affineShapeModel(const NrsfmResult& r, double variance_kept, int max_modes) {
  if (r.shapes.size() < 2) throw Error("affine shape model: needs at least two shapes");
  if (max_modes < 0) throw Error("affine shape model: max_modes must not be negative");
  const GpaResult gpa = generalisedProcrustes(r.shapes);
  ShapePcaOptions pca;
  pca.variance_fraction = variance_kept;
  pca.max_modes = max_modes > 0 ? max_modes : -1;
  return shapePca(gpa.aligned, pca).model;
}

}  // namespace aam25d
