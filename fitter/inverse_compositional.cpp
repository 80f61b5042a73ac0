#include "fitter/inverse_compositional.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "common/warp.h"
#include "fitter/fit_outcome.h"
#include "fitter/normal_equations.h"
#include "fitter/shape2d.h"

namespace aam25d {
namespace {

// The 2D basis S = [similarity, phi] (2v x (4 + n)).
Eigen::MatrixXd shapeBasis2d(const ShapeModel2D& pdm) {
  Eigen::MatrixXd S(pdm.s0.size(), 4 + pdm.modeCount());
  S << pdm.similarity, pdm.phi;
  return S;
}

struct State2d {
  Eigen::Vector4d q;
  Eigen::VectorXd p;
  Eigen::VectorXd lambda;
};

struct Warped2d {
  std::vector<Eigen::Vector2d> vertices;
  Eigen::VectorXf warped;
  std::string failure;
};

Warped2d warp2d(const FitModel& fm, const cv::Mat& grey, const State2d& st, double max_outside) {
  Warped2d w;
  if (!st.q.allFinite() || !st.p.allFinite()) {
    w.failure = "the parameters became non-finite";
    return w;
  }
  const Similarity2d N = similarityOf(fm.model().pdm2d, st.q);
  if (!(std::abs(N.A.determinant()) > 1e-8)) {
    w.failure = "the shape collapsed (zero scale)";
    return w;
  }
  w.vertices = shapeInstance2d(fm.model().pdm2d, st.p, st.q);
  int outside = 0;
  w.warped = sampleBilinear(grey, warpPositions(fm.frame(), w.vertices), &outside);
  if (outside > max_outside * fm.pixelCount())
    w.failure = "the face mesh left the image (" +
                std::to_string(100 * outside / std::max(1, fm.pixelCount())) + " % outside)";
  return w;
}

double rms(const Eigen::VectorXf& e) {
  return e.size() ? std::sqrt(e.cast<double>().squaredNorm() / e.size()) : 0.0;
}

// The residual the algorithm minimises: PO the error with the appearance projected out (and
// lambda its projection), SIC the error of the current appearance.
double residual2d(const FitModel& fm, const Eigen::VectorXf& warped, bool simultaneous,
                  Eigen::VectorXd* lambda, int threads) {
  if (!simultaneous) {
    const Eigen::VectorXf e = warped - fm.mean();
    *lambda = basisProject(fm.basis(), e, nullptr, threads);
    return rms(e - fm.basis() * lambda->cast<float>());
  }
  return rms(warped - appearanceInstance(fm, *lambda, threads));
}

HeadPose rollOnly(const ShapeModel2D& pdm, const Eigen::Vector4d& q) {
  const Similarity2d N = similarityOf(pdm, q);
  const double roll = std::atan2(N.A(1, 0), N.A(0, 0));
  HeadPose h;
  h.roll = roll * 180.0 / M_PI;
  h.pdm_to_camera.R = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return h;
}

void describeState(const FitModel& fm, const State2d& st, FitResult* r) {
  r->p = st.p;
  r->similarity = st.q;
  r->q.setZero();
  r->s_psi.resize(0);
  r->lambda = st.lambda;
  r->landmarks = shapeInstance2d(fm.model().pdm2d, st.p, st.q);
  r->shape_camera.resize(3, 0);
  r->head_pose = rollOnly(fm.model().pdm2d, st.q);
}

}  // namespace

RowMatrixXf steepestDescent2d(const FitModel& fm, const Eigen::Matrix2Xf& gradient) {
  const FitModel::WarpJacobian2d& J = fm.warpJacobian2d();
  RowMatrixXf sd = J.dx.array().colwise() * gradient.row(0).transpose().array();
  sd.array() += J.dy.array().colwise() * gradient.row(1).transpose().array();
  return sd;
}

std::vector<Eigen::Vector2d> composeInverseIncrement(
    const FitModel& fm, const std::vector<Eigen::Vector2d>& image_vertices,
    const Eigen::VectorXd& dr) {
  const ShapeModel2D& pdm = fm.model().pdm2d;
  const int v = pdm.vertexCount();
  const Eigen::VectorXd moved = pdm.s0 - shapeBasis2d(pdm) * dr;  // W(x; dr)^-1 of s0, 1st order
  const std::vector<Eigen::Vector3i>& tris = fm.frame().triangles;
  auto base = [&](int k) { return Eigen::Vector2d(pdm.s0[k], pdm.s0[v + k]); };
  std::vector<Eigen::Vector2d> out(v);
  for (int k = 0; k < v; ++k) {
    const Eigen::Vector2d y(moved[k], moved[v + k]);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int count = 0;
    for (int t : fm.vertexTriangles()[k]) {
      // Barycentric coordinates of y in the base triangle, applied to the current triangle:
      // the triangle's affine piece of W(x; r).
      const Eigen::Vector3i& tri = tris[t];
      Eigen::Matrix2d E;
      E << base(tri[1]) - base(tri[0]), base(tri[2]) - base(tri[0]);
      if (std::abs(E.determinant()) < 1e-12) continue;
      const Eigen::Vector2d ab = E.inverse() * (y - base(tri[0]));
      sum += (1 - ab.x() - ab.y()) * image_vertices[tri[0]] + ab.x() * image_vertices[tri[1]] +
             ab.y() * image_vertices[tri[2]];
      ++count;
    }
    // A vertex in no triangle (not in the mesh) keeps the displacement of the whole basis.
    out[k] = count ? Eigen::Vector2d(sum / count) : image_vertices[k];
  }
  return out;
}

FitResult fitInverseCompositional(const FitModel& fm, const Params& params, const cv::Mat& image,
                                  const InitialEstimate& start) {
  const Model& model = fm.model();
  if (!model.is2d()) throw Error("PO 2D and SIC 2D fit 2D models (aam25d-build --2d)");
  const bool simultaneous = params.algorithm == Algorithm::kSic2d;
  const int threads = params.threads;
  const int n = fm.shapeCount(), M = fm.appearanceCount(), P = 4 + n;
  State2d st;
  st.q = start.similarity;
  st.p = start.p.size() ? start.p : Eigen::VectorXd::Zero(n);
  st.lambda = start.lambda.size() ? start.lambda : Eigen::VectorXd::Zero(M);
  if (st.p.size() != n || st.lambda.size() != M)
    throw Error("the initial estimate has " + std::to_string(st.p.size()) + " shape and " +
                std::to_string(st.lambda.size()) + " appearance parameters; the model has " +
                std::to_string(n) + " and " + std::to_string(M));
  const cv::Mat grey = toGreyFloat(image);
  const FitModel::ProjectOut2d* po = simultaneous ? nullptr : &fm.projectOut2d();

  FitResult result;
  result.algorithm = params.algorithm;
  result.status = FitStatus::kIterationLimit;
  State2d best = st;
  double best_cost = std::numeric_limits<double>::infinity();
  Warped2d w;
  for (int it = 0; it < params.max_iterations; ++it) {
    w = warp2d(fm, grey, st, params.max_outside_fraction);
    if (params.record_iterates && !w.vertices.empty())
      result.iterate_landmarks.push_back(w.vertices);
    if (!w.failure.empty()) {
      result.status = FitStatus::kDiverged;
      result.message = w.failure;
      break;
    }
    Eigen::VectorXd dr;
    if (!simultaneous) {
      // PO: dr = H^-1 SD_po^T (I(W) - A0); the projected-out SD images make the appearance part
      // of the error drop out by themselves.
      const Eigen::VectorXf e = w.warped - fm.mean();
      Eigen::VectorXd lambda = basisProject(fm.basis(), e, nullptr, threads);
      result.cost.push_back(rms(e - fm.basis() * lambda.cast<float>()));
      st.lambda = lambda;
      if (result.cost.back() < best_cost) {
        best_cost = result.cost.back();
        best = st;
      }
      dr = solveSymmetric(po->hessian, (po->sd.transpose() * e).cast<double>());
    } else {
      // SIC: SD = [grad A(lambda) dW/dr, A_1 .. A_M], error I(W) - A(lambda).
      const Eigen::VectorXf a = appearanceInstance(fm, st.lambda, threads);
      const Eigen::VectorXf e = w.warped - a;
      result.cost.push_back(rms(e));
      if (result.cost.back() < best_cost) {
        best_cost = result.cost.back();
        best = st;
      }
      const RowMatrixXf sd = steepestDescent2d(fm, fm.gradient()(a));
      Eigen::MatrixXd H(P + M, P + M);
      const Eigen::MatrixXd Hsa = (sd.transpose() * fm.basis()).cast<double>();
      H << (sd.transpose() * sd).cast<double>(), Hsa, Hsa.transpose(),
          Eigen::MatrixXd::Identity(M, M);
      Eigen::VectorXd b(P + M);
      b << (sd.transpose() * e).cast<double>(), basisProject(fm.basis(), e, nullptr, threads);
      const Eigen::VectorXd d = solveSymmetric(H, b);
      dr = d.head(P);
      st.lambda += d.tail(M);
    }
    result.iterations = it + 1;
    if (!dr.allFinite()) {
      result.status = FitStatus::kDiverged;
      result.message = "the parameter update became non-finite";
      break;
    }
    const Shape2dParameters next =
        shapeParameters2d(model.pdm2d, composeInverseIncrement(fm, w.vertices, dr));
    st.q = next.q;
    st.p = next.p;
    if (dr.norm() <= params.epsilon) {
      result.status = FitStatus::kConverged;
      break;
    }
  }

  double final_error = std::numeric_limits<double>::infinity();
  if (result.status != FitStatus::kDiverged) {
    w = warp2d(fm, grey, st, params.max_outside_fraction);
    if (params.record_iterates && !w.vertices.empty())
      result.iterate_landmarks.push_back(w.vertices);
    if (w.failure.empty())
      final_error = residual2d(fm, w.warped, simultaneous, &st.lambda, threads);
    // Gauss-Newton does not guarantee descent: return the best iterate if the last was worse.
    if (std::isfinite(best_cost) && !(final_error <= best_cost)) {
      st = best;
      w = warp2d(fm, grey, st, params.max_outside_fraction);
      final_error = w.failure.empty() ? residual2d(fm, w.warped, simultaneous, &st.lambda, threads)
                                      : best_cost;
    }
  }
  describeState(fm, st, &result);
  if (result.status != FitStatus::kDiverged) {
    judgeFinalError(&result, final_error);
  } else if (!result.cost.empty()) {
    result.error = result.cost.back();
  }
  return result;
}

FitResult describe2d(const FitModel& fm, const cv::Mat& image, const InitialEstimate& at) {
  State2d st;
  st.q = at.similarity;
  st.p = at.p.size() ? at.p : Eigen::VectorXd::Zero(fm.shapeCount());
  st.lambda = Eigen::VectorXd::Zero(fm.appearanceCount());
  if (st.p.size() != fm.shapeCount()) throw Error("describe: wrong number of shape parameters");
  const cv::Mat grey = toGreyFloat(image);
  const Warped2d w = warp2d(fm, grey, st, 1.0);
  FitResult r;
  r.status = FitStatus::kConverged;
  if (!w.failure.empty()) {
    r.status = FitStatus::kDiverged;
    r.message = w.failure;
  } else {
    r.error = residual2d(fm, w.warped, false, &st.lambda, 1);
  }
  describeState(fm, st, &r);
  return r;
}

}  // namespace aam25d
