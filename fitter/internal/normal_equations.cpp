#include "fitter/internal/normal_equations.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "fitter/internal/basis_kernels.h"
#include "fitter/internal/parallel.h"

namespace aam25d {

Eigen::MatrixXd gradientBasisCoupling(const TextureFrame& frame, const Eigen::Matrix2Xf& gradient,
                                      const RowMatrixXf& basis, const std::vector<int>* pixels,
                                      int threads) {
  const int v = static_cast<int>(frame.vertices.size());
  const int M = static_cast<int>(basis.cols());
  const int n = frame.pixelCount();
  if (gradient.cols() != basis.rows() || n == 0 || basis.rows() % n != 0)
    throw Error("gradientBasisCoupling: the gradient and basis do not match the frame");
  const int count = pixels ? static_cast<int>(pixels->size()) : static_cast<int>(basis.rows());
  const int chunks = chunkCount(threads, count);
  std::vector<RowMatrixXf> acc(chunks, RowMatrixXf::Zero(2 * v, M));
  parallelChunks(threads, count, [&](int chunk, int begin, int end) {
    RowMatrixXf& out = acc[chunk];
    for (int j = begin; j < end; ++j) {
      const int i = pixels ? (*pixels)[j] : j;  // a sample; its pixel is i mod n
      const int pixel = i % n;
      const Eigen::Vector3i& tri = frame.triangles[frame.pixel_triangle[pixel]];
      const auto row = basis.row(i);
      for (int k = 0; k < 3; ++k) {
        const float w = static_cast<float>(frame.weights(k, pixel));
        out.row(2 * tri[k]).noalias() += (w * gradient(0, i)) * row;
        out.row(2 * tri[k] + 1).noalias() += (w * gradient(1, i)) * row;
      }
    }
  });
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(2 * v, M);
  for (const RowMatrixXf& a : acc) sum += a.cast<double>();
  return sum;
}

std::vector<Eigen::Matrix2f> frameFromImageJacobians(
    const TextureFrame& frame, const std::vector<Eigen::Vector2d>& image_vertices,
    double max_gain) {
  std::vector<Eigen::Matrix2f> J(frame.triangles.size());
  for (size_t t = 0; t < frame.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = frame.triangles[t];
    Eigen::Matrix2d F, I;
    F << frame.vertices[tri[1]] - frame.vertices[tri[0]],
        frame.vertices[tri[2]] - frame.vertices[tri[0]];
    I << image_vertices[tri[1]] - image_vertices[tri[0]],
        image_vertices[tri[2]] - image_vertices[tri[0]];
    J[t].setZero();
    // A triangle seen from behind shows whatever hides it: its gradient means nothing.
    if (!I.allFinite() || !(I.determinant() * F.determinant() > 0)) continue;
    Eigen::Matrix2d j = F * I.inverse();
    // Nearly edge-on triangles: cap the gain so that a few squashed pixels cannot dominate.
    // With j^T j = V diag(s^2) V^T, j V diag(min(s, cap) / s) V^T caps the singular values.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(j.transpose() * j);
    const Eigen::Vector2d sv = eig.eigenvalues().cwiseMax(0).cwiseSqrt();
    Eigen::Vector2d factor;
    for (int i = 0; i < 2; ++i) factor[i] = sv[i] > max_gain ? max_gain / sv[i] : 1.0;
    j = j * eig.eigenvectors() * factor.asDiagonal() * eig.eigenvectors().transpose();
    J[t] = j.cast<float>();
  }
  return J;
}

std::vector<Eigen::Matrix2f> frameFromImageSimilarity(
    const TextureFrame& frame, const std::vector<Eigen::Vector2d>& image_vertices) {
  // image = [a -b; b a] frame + t in least squares (centred coordinates).
  const size_t v = frame.vertices.size();
  Eigen::Vector2d fc = Eigen::Vector2d::Zero(), ic = Eigen::Vector2d::Zero();
  for (size_t k = 0; k < v; ++k) {
    fc += frame.vertices[k];
    ic += image_vertices[k];
  }
  fc /= v;
  ic /= v;
  double a = 0, b = 0, norm = 0;
  for (size_t k = 0; k < v; ++k) {
    const Eigen::Vector2d f = frame.vertices[k] - fc, i = image_vertices[k] - ic;
    a += f.dot(i);
    b += f.x() * i.y() - f.y() * i.x();
    norm += f.squaredNorm();
  }
  a /= norm;
  b /= norm;
  Eigen::Matrix2d S;
  S << a, -b, b, a;
  Eigen::Matrix2f J = Eigen::Matrix2f::Zero();
  if (std::abs(S.determinant()) > 1e-12 && S.allFinite()) J = S.inverse().cast<float>();
  return std::vector<Eigen::Matrix2f>(frame.triangles.size(), J);
}

Eigen::Matrix2Xf imageGradient(const TextureFrame& frame, const Eigen::Matrix2Xf& frame_gradient,
                               const std::vector<Eigen::Matrix2f>& J, int threads) {
  const int n = frame.pixelCount();
  if (n == 0 || frame_gradient.cols() % n != 0)
    throw Error("imageGradient: the gradient does not match the frame");
  Eigen::Matrix2Xf g(2, frame_gradient.cols());
  parallelChunks(threads, static_cast<int>(g.cols()), [&](int, int begin, int end) {
    for (Eigen::Index s = begin; s < end; ++s)
      g.col(s) = J[frame.pixel_triangle[s % n]].transpose() * frame_gradient.col(s);
  });
  return g;
}

Eigen::MatrixXd couplingFromTriangles(const TextureFrame& frame, const Eigen::VectorXf& contracted,
                                      const std::vector<Eigen::Matrix2f>& J, int M) {
  const int v = static_cast<int>(frame.vertices.size());
  RowMatrixXf out = RowMatrixXf::Zero(2 * v, M);
  for (size_t t = 0; t < frame.triangles.size(); ++t)
    for (int j = 0; j < 3; ++j) {
      const int k = frame.triangles[t][j];
      for (int e = 0; e < 2; ++e) {
        const auto block = contracted.segment(((t * 3 + j) * 2 + e) * M, M).transpose();
        out.row(2 * k).noalias() += J[t](e, 0) * block;
        out.row(2 * k + 1).noalias() += J[t](e, 1) * block;
      }
    }
  return out.cast<double>();
}

Eigen::MatrixXd couplingFromVertices(const Eigen::VectorXf& contracted, const Eigen::Matrix2f& J,
                                     int v, int M) {
  RowMatrixXf out(2 * v, M);
  for (int k = 0; k < v; ++k) {
    const auto gx = contracted.segment((k * 2 + 0) * M, M).transpose();
    const auto gy = contracted.segment((k * 2 + 1) * M, M).transpose();
    out.row(2 * k) = J(0, 0) * gx + J(1, 0) * gy;
    out.row(2 * k + 1) = J(0, 1) * gx + J(1, 1) * gy;
  }
  return out.cast<double>();
}

Eigen::MatrixXd weightedBasisGram(const RowMatrixXf& basis, const std::vector<int>& outliers) {
  const int M = static_cast<int>(basis.cols());
  Eigen::MatrixXd gram = Eigen::MatrixXd::Identity(M, M);
  if (outliers.empty()) return gram;
  RowMatrixXf rows(outliers.size(), M);
  for (size_t j = 0; j < outliers.size(); ++j) rows.row(j) = basis.row(outliers[j]);
  gram -= (rows.transpose() * rows).cast<double>();
  return gram;
}

Eigen::VectorXd basisProject(const RowMatrixXf& basis, const Eigen::VectorXf& e,
                             const Eigen::VectorXf* weights, int threads) {
  const int n = static_cast<int>(basis.rows());
  const int chunks = chunkCount(threads, n);
  std::vector<Eigen::VectorXf> acc(chunks, Eigen::VectorXf::Zero(basis.cols()));
  parallelChunks(threads, n, [&](int chunk, int begin, int end) {
    const int len = end - begin;
    if (weights)
      acc[chunk].noalias() += basis.middleRows(begin, len).transpose() *
                              (e.segment(begin, len).cwiseProduct(weights->segment(begin, len)));
    else
      acc[chunk].noalias() += basis.middleRows(begin, len).transpose() * e.segment(begin, len);
  });
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(basis.cols());
  for (const Eigen::VectorXf& a : acc) sum += a.cast<double>();
  return sum;
}

namespace {

double rmsOf(const Eigen::VectorXd& x) {
  return x.size() ? std::sqrt(x.squaredNorm() / x.size()) : 0.0;
}

}  // namespace

double projectedOutResidual(const FitModel& fm, const Eigen::VectorXf& warped,
                            Eigen::VectorXd* lambda, int threads) {
  const Eigen::VectorXf e = warped - fm.mean();
  *lambda = basisProject(fm.basis(), e, nullptr, threads);
  const Eigen::VectorXf r = e - fm.basis() * lambda->cast<float>();
  return rmsOf(r.cast<double>());
}

double unexplainedShare(const FitModel& fm, const Eigen::VectorXf& warped) {
  Eigen::VectorXd lambda;
  const double residual = projectedOutResidual(fm, warped, &lambda, 1);
  // About its offset: the constant texture, whitened (s .* 1) for a model weighing its samples,
  // where removing the plain average would leave part of what the offset explains in the spread.
  const Eigen::VectorXd w = warped.cast<double>();
  const Eigen::VectorXd offset = fm.whitened() ? Eigen::VectorXd(fm.sampleScale().cast<double>())
                                               : Eigen::VectorXd::Ones(w.size());
  const double offset_norm2 = offset.squaredNorm();
  const double spread =
      rmsOf(offset_norm2 > 0 ? Eigen::VectorXd(w - (offset.dot(w) / offset_norm2) * offset) : w);
  // A constant texture leaves rounding alone in the spread.
  return spread > 1e-6 * rmsOf(w) ? residual / spread : INFINITY;
}

Eigen::VectorXf appearanceInstance(const FitModel& fm, const Eigen::VectorXd& lambda, int threads) {
  const int n = fm.sampleCount();
  const RowMatrixXf& A = fm.basis();
  const int m = static_cast<int>(A.cols());
  Eigen::VectorXf a(n);
  const Eigen::VectorXf l = lambda.cast<float>();
  parallelChunks(threads, n, [&](int, int begin, int end) {
    appearanceRows(A.data() + static_cast<long>(begin) * m, end - begin, m,
                   fm.mean().data() + begin, l.data(), a.data() + begin);
  });
  return a;
}

Eigen::VectorXd appearanceAndProjection(const FitModel& fm, const Eigen::VectorXd& lambda,
                                        const Eigen::VectorXf& warped, int threads,
                                        Eigen::VectorXf* appearance, Eigen::VectorXf* error) {
  const int n = fm.sampleCount();
  const RowMatrixXf& A = fm.basis();
  const int m = static_cast<int>(A.cols());
  const Eigen::VectorXf l = lambda.cast<float>();
  appearance->resize(n);
  if (error) error->resize(n);
  const int chunks = chunkCount(threads, n);
  std::vector<Eigen::VectorXf> acc(chunks, Eigen::VectorXf::Zero(m));
  parallelChunks(threads, n, [&](int chunk, int begin, int end) {
    appearanceAndProjectionRows(A.data() + static_cast<long>(begin) * m, end - begin, m,
                                fm.mean().data() + begin, l.data(), warped.data() + begin,
                                appearance->data() + begin, acc[chunk].data());
    if (error)  // while this piece is in cache
      error->segment(begin, end - begin) =
          appearance->segment(begin, end - begin) - warped.segment(begin, end - begin);
  });
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(m);
  for (const Eigen::VectorXf& a : acc) sum += a.cast<double>();
  return sum;
}

Eigen::VectorXd solveSymmetric(const Eigen::MatrixXd& H, const Eigen::VectorXd& b) {
  Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
  if (ldlt.info() == Eigen::Success && ldlt.isPositive()) {
    const Eigen::VectorXd x = ldlt.solve(b);
    if (x.allFinite()) return x;
  }
  const double ridge = 1e-9 * std::max(1.0, H.diagonal().cwiseAbs().maxCoeff());
  Eigen::MatrixXd Hr = H;
  Hr.diagonal().array() += ridge;
  return Hr.ldlt().solve(b);
}

}  // namespace aam25d
