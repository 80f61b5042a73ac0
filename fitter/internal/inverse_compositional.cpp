#include "fitter/internal/inverse_compositional.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

#include "common/error.h"
#include "common/warp.h"
#include "fitter/algorithms.h"
#include "fitter/internal/constraint_2d3d.h"
#include "fitter/internal/normal_equations.h"
#include "fitter/internal/parameter_prior.h"
#include "fitter/internal/pose.h"
#include "fitter/internal/shape2d.h"

namespace aam25d {
namespace {

// The 2D basis S = [similarity, phi] (2v x (4 + n)).
Eigen::MatrixXd shapeBasis2d(const ShapeModel2D& pdm) {
  Eigen::MatrixXd S(pdm.s0.size(), 4 + pdm.modeCount());
  S << pdm.similarity, pdm.phi;
  return S;
}

struct Warped2d {
  std::vector<Eigen::Vector2d> vertices;
  Eigen::VectorXf warped;
  std::string failure;
};

Warped2d warp2d(const FitModel& fm, const cv::Mat& features, const FitState& st,
                double max_outside) {
  Warped2d w;
  if (!st.similarity.allFinite() || !st.p.allFinite()) {
    w.failure = "the parameters became non-finite";
    return w;
  }
  const Similarity2d N = similarityOf(fm.model().pdm2d, st.similarity);
  if (!(std::abs(N.A.determinant()) > 1e-8)) {
    w.failure = "the shape collapsed (zero scale)";
    return w;
  }
  w.vertices = shapeInstance2d(fm.model().pdm2d, st.p, st.similarity);
  int outside = 0;
  w.warped = sampleBilinear(features, warpPositions(fm.frame(), w.vertices), &outside);
  fm.whiten(&w.warped);
  if (outside > max_outside * fm.pixelCount())
    w.failure = "the face mesh left the image (" +
                std::to_string(100 * outside / std::max(1, fm.pixelCount())) + " % outside)";
  return w;
}

double rms(const Eigen::VectorXf& e) {
  return e.size() ? std::sqrt(e.cast<double>().squaredNorm() / e.size()) : 0.0;
}

HeadPose rollOnly(const ShapeModel2D& pdm, const Eigen::Vector4d& q) {
  const Similarity2d N = similarityOf(pdm, q);
  const double roll = std::atan2(N.A(1, 0), N.A(0, 0));
  HeadPose h;
  h.roll = roll * 180.0 / M_PI;
  h.pdm_to_camera.R = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return h;
}

void describeState(const FitModel& fm, const FitState& st, FitResult* r) {
  r->p = st.p;
  r->similarity = st.similarity;
  r->q.setZero();
  r->s_psi.resize(0);
  r->lambda = st.lambda;
  r->landmarks = shapeInstance2d(fm.model().pdm2d, st.p, st.similarity);
  r->shape_camera.resize(3, 0);
  r->head_pose = rollOnly(fm.model().pdm2d, st.similarity);
  r->p3d.resize(0);
  r->weak_perspective_scale = 0;
  if (st.p3d.size() == 0) return;
  // 2D+3D: the 3D instance in the camera's axes at the weak-perspective scale (pixels; its
  // depth is unknown, so z is relative to the face's origin), and its rotation as the pose.
  const ScaledOrthographic& c = st.camera3d;
  const Points3 X = shape3dInstance(fm.model().shape3d, st.p3d);
  r->p3d = st.p3d;
  r->weak_perspective_scale = c.scale;
  r->shape_camera = (c.scale * c.R * X).colwise() + Eigen::Vector3d(c.t.x(), c.t.y(), 0);
  r->head_pose = headPoseOf(RigidTransform{c.R, Eigen::Vector3d::Zero()});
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

namespace {

// The steps both 2D variants share: the warp of (similarity, p), the composition update and
// the description of a state. Each variant forms its own error image and solves its own system.
class InverseCompositional2d : public FitIteration {
 public:
  InverseCompositional2d(const FitModel& fm, const Params& params, const cv::Mat& features)
      : fm_(fm),
        params_(params),
        features_(features),
        prior_(fm, priorWeight(fm.model(), params)),
        constrained_(uses3dConstraint(params.algorithm)) {}

  std::string evaluateWarp(const FitState& st) override {
    w_ = warp2d(fm_, features_, st, params_.max_outside_fraction);
    return w_.failure;
  }
  std::vector<Eigen::Vector2d> warpLandmarks() const override { return w_.vertices; }

  // W(x; r) <- W(x; r) o W(x; dr)^-1, read back as (similarity, p); 2D+3D: theta += dtheta.
  void update(const Increment& d, FitState* st) const override {
    if (d.appearance.size()) st->lambda += d.appearance;
    const int P = 4 + fm_.shapeCount();
    const Shape2dParameters next = shapeParameters2d(
        fm_.model().pdm2d, composeInverseIncrement(fm_, w_.vertices, d.warp.head(P)));
    st->similarity = next.q;
    st->p = next.p;
    if (!constrained_) return;
    Shape3dState s3{st->p3d, st->camera3d};
    apply3dIncrement(d.warp.tail(d.warp.size() - P), &s3);
    st->p3d = s3.p3;
    st->camera3d = s3.camera;
  }

  StateError stateError(FitState* st) override {
    StateError out;
    const Warped2d w = warp2d(fm_, features_, *st, params_.max_outside_fraction);
    if (!w.failure.empty())
      out.failure = w.failure;
    else
      out.error = residual(w.warped, &st->lambda);
    return out;
  }
  std::vector<Eigen::Vector2d> landmarksOf(const FitState& st) const override {
    return shapeInstance2d(fm_.model().pdm2d, st.p, st.similarity);
  }
  void describe(const FitState& st, FitResult* result) const override {
    describeState(fm_, st, result);
  }

 protected:
  // The residual the variant minimises at a warped image (it may set lambda).
  virtual double residual(const Eigen::VectorXf& warped, Eigen::VectorXd* lambda) const = 0;

  // The shape prior on p, which follows the similarity's 4 rows; the composition moves p by
  // -dp to first order.
  void addShapePrior(const FitState& st, Eigen::MatrixXd* H, Eigen::VectorXd* b) const {
    if (prior_.active()) ParameterPrior::add(prior_.shapePrecision(), st.p, 4, false, H, b);
  }

  // 2D+3D: K ||F + G dr + J3 dtheta||^2 (fitter/internal/constraint_2d3d.h) and the MAP prior on p3 added
  // to H d = b, whose first 4 + n rows are dr; dtheta's rows are appended after the others.
  void addConstraint(const FitState& st, Eigen::MatrixXd* H, Eigen::VectorXd* b) const {
    if (!constrained_) return;
    const ShapeModel& shape3d = fm_.model().shape3d;
    const Shape3dState s3{st.p3d, st.camera3d};
    const Eigen::MatrixXd G = updateJacobian2d(fm_, w_.vertices);
    const Eigen::MatrixXd J3 = constraintJacobian3d(shape3d, s3);
    const Eigen::VectorXd F = constraintResidual(shape3d, w_.vertices, s3);
    const double K = params_.constraint_weight;
    const Eigen::Index P = G.cols(), S = H->rows(), Q = J3.cols();
    H->conservativeResize(S + Q, S + Q);
    b->conservativeResize(S + Q);
    H->rightCols(Q).setZero();
    H->bottomRows(Q).setZero();
    H->topLeftCorner(P, P) += K * G.transpose() * G;
    H->block(0, S, P, Q) = K * G.transpose() * J3;
    H->block(S, 0, Q, P) = H->block(0, S, P, Q).transpose();
    H->bottomRightCorner(Q, Q) = K * J3.transpose() * J3;
    b->head(P) -= K * G.transpose() * F;
    b->tail(Q) = -K * J3.transpose() * F;
    if (prior_.active() && shape3d.modeCount() > 0)
      ParameterPrior::add(prior_.scale() * shape3d.variances.cwiseMax(1e-12).cwiseInverse(), st.p3d,
                          static_cast<int>(S), true, H, b);
  }

  // The increment of a solve whose rows are [dr, appearance (m), dtheta].
  Increment split(const Eigen::VectorXd& d, int appearance) const {
    const int P = 4 + fm_.shapeCount();
    Increment out;
    out.appearance = d.segment(P, appearance);
    out.warp.resize(d.size() - appearance);
    out.warp << d.head(P), d.tail(d.size() - P - appearance);
    return out;
  }

  const FitModel& fm_;
  Params params_;
  cv::Mat features_;
  ParameterPrior prior_;
  bool constrained_;  // PO 2D+3D, SIC 2D+3D
  Warped2d w_;
};

// PO: dr = H^-1 SD_po^T (I(W) - A0); the projected-out steepest-descent images (constant, as
// their Hessian) make the appearance part of the error drop out by themselves.
class ProjectOut2d : public InverseCompositional2d {
 public:
  using InverseCompositional2d::InverseCompositional2d;

  double formErrorImage(FitState* st, std::string*) override {
    e_ = w_.warped - fm_.mean();
    const Eigen::VectorXd lambda = basisProject(fm_.basis(), e_, nullptr, params_.threads);
    st->lambda = lambda;
    return rms(e_ - fm_.basis() * lambda.cast<float>());
  }
  Increment solveIncrement(const FitState& st) override {
    const FitModel::ProjectOut2d& po = fm_.projectOut2d();
    Eigen::VectorXd b = (po.sd.transpose() * e_).cast<double>();
    if (!prior_.active() && !constrained_) return {solveSymmetric(po.hessian, b), {}};
    Eigen::MatrixXd H = po.hessian;
    addShapePrior(st, &H, &b);
    addConstraint(st, &H, &b);
    return {solveSymmetric(H, b), {}};
  }

 protected:
  double residual(const Eigen::VectorXf& warped, Eigen::VectorXd* lambda) const override {
    return projectedOutResidual(fm_, warped, lambda, params_.threads);
  }

 private:
  Eigen::VectorXf e_;
};

// SIC: SD = [grad A(lambda) dW/dr, A_1 .. A_M], error I(W) - A(lambda); the steepest-descent
// images and the Hessian are recomputed every iteration.
class SimultaneousInverseCompositional2d : public InverseCompositional2d {
 public:
  using InverseCompositional2d::InverseCompositional2d;

  double formErrorImage(FitState* st, std::string*) override {
    a_ = appearanceInstance(fm_, st->lambda, params_.threads);
    e_ = w_.warped - a_;
    return rms(e_);
  }
  Increment solveIncrement(const FitState& st) override {
    const int P = 4 + fm_.shapeCount(), M = fm_.appearanceCount();
    const RowMatrixXf sd = steepestDescent2d(fm_, fm_.gradient()(a_));
    Eigen::MatrixXd H(P + M, P + M);
    const Eigen::MatrixXd Hsa = (sd.transpose() * fm_.basis()).cast<double>();
    H << (sd.transpose() * sd).cast<double>(), Hsa, Hsa.transpose(),
        Eigen::MatrixXd::Identity(M, M);
    Eigen::VectorXd b(P + M);
    b << (sd.transpose() * e_).cast<double>(),
        basisProject(fm_.basis(), e_, nullptr, params_.threads);
    addShapePrior(st, &H, &b);
    if (prior_.active())
      ParameterPrior::add(prior_.appearancePrecision(), st.lambda, P, true, &H, &b);
    addConstraint(st, &H, &b);
    return split(solveSymmetric(H, b), M);
  }

 protected:
  double residual(const Eigen::VectorXf& warped, Eigen::VectorXd* lambda) const override {
    return rms(warped - appearanceInstance(fm_, *lambda, params_.threads));
  }

 private:
  Eigen::VectorXf a_, e_;
};

}  // namespace

void precompute2d(const FitModel& fm, const Params& params) {
  if (isSimultaneous(params.algorithm))
    fm.warpJacobian2d();  // SIC's steepest-descent images
  else
    fm.projectOut2d();  // PO's constant images and Hessian
}

std::unique_ptr<FitIteration> makeIteration2d(const FitModel& fm, const Params& params,
                                              const cv::Mat& features) {
  if (!fm.model().is2d()) throw Error("PO 2D and SIC 2D fit 2D models (aam25d-build --2d)");
  if (isSimultaneous(params.algorithm))
    return std::make_unique<SimultaneousInverseCompositional2d>(fm, params, features);
  return std::make_unique<ProjectOut2d>(fm, params, features);
}

FitResult describe2d(const FitModel& fm, const cv::Mat& image, const InitialEstimate& at) {
  FitState st;
  st.similarity = at.similarity;
  st.p = at.p.size() ? at.p : Eigen::VectorXd::Zero(fm.shapeCount());
  st.lambda = Eigen::VectorXd::Zero(fm.appearanceCount());
  if (st.p.size() != fm.shapeCount()) throw Error("describe: wrong number of shape parameters");
  const cv::Mat features = fm.featuresOf(toGreyFloat(image));
  const Warped2d w = warp2d(fm, features, st, 1.0);
  FitResult r;
  r.status = FitStatus::kConverged;
  if (!w.failure.empty()) {
    r.status = FitStatus::kDiverged;
    r.message = w.failure;
  } else {
    r.error = projectedOutResidual(fm, w.warped, &st.lambda, 1);
  }
  describeState(fm, st, &r);
  return r;
}

double unexplainedShare2d(const FitModel& fm, const cv::Mat& features, const Eigen::VectorXd& p,
                          const Eigen::Vector4d& similarity) {
  FitState st;
  st.similarity = similarity;
  st.p = p;
  const Warped2d w = warp2d(fm, features, st, 1.0);
  return w.failure.empty() ? unexplainedShare(fm, w.warped) : INFINITY;
}

}  // namespace aam25d
