#include "fitter/internal/appearance_policy.h"

#include <Eigen/Cholesky>

#include "fitter/algorithms.h"
#include "fitter/internal/normal_equations.h"

namespace aam25d {
namespace {

// Applies the weighting step to `out`; fails when no pixel is left.
std::string weigh(const FitModel& fm, const RobustWeighting& weighting, const WarpEvaluation& ev,
                  ErrorImage* out) {
  out->weighted = true;
  out->robust = weighting(ev, out->error);
  if (static_cast<int>(out->robust.outliers.size()) >= fm.sampleCount())
    return "no pixel is visible and within the robust threshold";
  return "";
}

class Simultaneous : public AppearancePolicy {
 public:
  Simultaneous(const FitModel& fm, int threads, const RobustWeighting* weighting,
               const ParameterPrior& prior)
      : fm_(fm), threads_(threads), weighting_(weighting), prior_(prior) {}

  std::string formErrorImage(const WarpEvaluation& ev, FitState* st,
                             ErrorImage* out) const override {
    if (!weighting_) {  // A^T E = A^T A0 + lambda - A^T I(W) (A orthonormal): one pass over A
      out->AtE = fm_.basisDotMean() + st->lambda -
                 appearanceAndProjection(fm_, st->lambda, ev.warped, threads_, &out->appearance,
                                         &out->error);
    } else {
      out->appearance = appearanceInstance(fm_, st->lambda, threads_);
      out->error = out->appearance - ev.warped;
    }
    return weighting_ ? weigh(fm_, *weighting_, ev, out) : "";
  }

  const Eigen::VectorXf* gradientTexture(const ErrorImage& e) const override {
    return &e.appearance;
  }

  // H = [V'B'WBV, -V'B'WA; -A'WBV, A'WA], b = [V'B'WE; -A'WE].
  Increment solve(const ShapePoseSystem& sys, const Gradient& gradient,
                  const GradientPolicy& gradient_policy, const ErrorImage& e,
                  const FitState& st) const override {
    if (!e.weighted) {
      const ReducedSystem r = reduceWithDiagonalAppearance(sys, gradient, gradient_policy, e, st);
      const Eigen::VectorXd dw = solveSymmetric(r.H, r.b);
      return {dw, r.lambda_base - r.lambda_of_warp * dw};
    }
    const int M = fm_.appearanceCount(), P = static_cast<int>(sys.b.size());
    Eigen::MatrixXd H;
    Eigen::VectorXd b;
    weightedNormalEquations(sys, gradient, gradient_policy, e, st, &H, &b);
    const Eigen::VectorXd dr = solveSymmetric(H, b);
    return {dr.head(P), dr.tail(M)};
  }

  // With H = [H_ww, H_wl; H_lw, H_ll] and b = [b_w; b_l]: (H_ww - H_wl H_ll^-1 H_lw) d = b_w -
  // H_wl H_ll^-1 b_l, and the appearance increment H_ll^-1 (b_l - H_lw d).
  ReducedSystem reduce(const ShapePoseSystem& sys, const Gradient& gradient,
                       const GradientPolicy& gradient_policy, const ErrorImage& e,
                       const FitState& st) const override {
    if (!e.weighted) return reduceWithDiagonalAppearance(sys, gradient, gradient_policy, e, st);
    const int M = fm_.appearanceCount(), P = static_cast<int>(sys.b.size());
    Eigen::MatrixXd H;
    Eigen::VectorXd b;
    weightedNormalEquations(sys, gradient, gradient_policy, e, st, &H, &b);
    const Eigen::LDLT<Eigen::MatrixXd> Hll(H.bottomRightCorner(M, M));
    ReducedSystem r;
    r.lambda_of_warp = Hll.solve(H.bottomLeftCorner(M, P));
    r.lambda_base = Hll.solve(b.tail(M));
    r.H = H.topLeftCorner(P, P) - H.topRightCorner(P, M) * r.lambda_of_warp;
    r.b = b.head(P) - H.topRightCorner(P, M) * r.lambda_base;
    return r;
  }

 private:
  // Unweighted, A'WA is the identity (A orthonormal) and the prior adds a diagonal D, so H_ll^-1
  // is D^-1: the reduced system without factorising the (n + 6 + m + 2)^2 whole one.
  ReducedSystem reduceWithDiagonalAppearance(const ShapePoseSystem& sys, const Gradient& gradient,
                                             const GradientPolicy& gradient_policy,
                                             const ErrorImage& e, const FitState& st) const {
    const int M = fm_.appearanceCount();
    const Eigen::MatrixXd Hpl =
        -sys.V.transpose() * gradient_policy.basisCoupling(gradient, st.lambda);
    Eigen::VectorXd D = Eigen::VectorXd::Ones(M);
    Eigen::VectorXd bl = -e.AtE;
    if (prior_.active()) {
      D += prior_.appearancePrecision();
      bl -= prior_.appearancePrecision().cwiseProduct(st.lambda);
    }
    const Eigen::VectorXd Dinv = D.cwiseInverse();
    ReducedSystem r;
    r.lambda_of_warp = Dinv.asDiagonal() * Hpl.transpose();
    r.lambda_base = Dinv.cwiseProduct(bl);
    r.H = sys.H - Hpl * r.lambda_of_warp;
    r.b = sys.b - Hpl * r.lambda_base;
    return r;
  }

  // The whole weighted system (the unweighted one is reduceWithDiagonalAppearance's).
  void weightedNormalEquations(const ShapePoseSystem& sys, const Gradient& gradient,
                               const GradientPolicy& gradient_policy, const ErrorImage& e,
                               const FitState& st, Eigen::MatrixXd* H, Eigen::VectorXd* b) const {
    const int M = fm_.appearanceCount(), P = static_cast<int>(sys.b.size());
    Eigen::MatrixXd BtWA = gradient_policy.basisCoupling(gradient, st.lambda);
    if (!e.robust.outliers.empty())
      BtWA -= gradientBasisCoupling(fm_.frame(), gradient.image, fm_.basis(), &e.robust.outliers,
                                    threads_);
    const Eigen::MatrixXd AtWA = weightedBasisGram(fm_.basis(), e.robust.outliers);
    const Eigen::VectorXd AtWE = basisProject(fm_.basis(), e.error, e.weights(), threads_);
    H->resize(P + M, P + M);
    const Eigen::MatrixXd Hpl = -sys.V.transpose() * BtWA;
    *H << sys.H, Hpl, Hpl.transpose(), AtWA;
    b->resize(P + M);
    *b << sys.b, -AtWE;
    if (prior_.active())
      ParameterPrior::add(prior_.appearancePrecision(), st.lambda, P, true, H, b);
  }

 private:
  const FitModel& fm_;
  int threads_;
  const RobustWeighting* weighting_;
  const ParameterPrior& prior_;
};

// What the normalisation policies share: lambda is settled before the solve, so the
// efficient gradient is A0's (eq. 30) and the system is the shape/pose one alone (eqs. 27, 36).
class Normalised : public AppearancePolicy {
 public:
  Normalised(const FitModel& fm, int threads, const ParameterPrior& prior)
      : fm_(fm), threads_(threads), prior_(prior) {}
  const Eigen::VectorXf* gradientTexture(const ErrorImage&) const override { return nullptr; }
  Increment solve(const ShapePoseSystem& sys, const Gradient&, const GradientPolicy&,
                  const ErrorImage&, const FitState&) const override {
    return {solveSymmetric(sys.H, sys.b), {}};
  }
  ReducedSystem reduce(const ShapePoseSystem& sys, const Gradient&, const GradientPolicy&,
                       const ErrorImage&, const FitState&) const override {
    return {sys.H, sys.b, {}, {}};
  }

 protected:
  const FitModel& fm_;
  int threads_;
  const ParameterPrior& prior_;
};

class Projected : public Normalised {
 public:
  using Normalised::Normalised;

  std::string formErrorImage(const WarpEvaluation& ev, FitState* st,
                             ErrorImage* out) const override {
    prepareReport(ev, st);
    out->appearance = appearanceInstance(fm_, st->lambda, threads_);
    out->error = out->appearance - ev.warped;
    return "";
  }
  void prepareReport(const WarpEvaluation& ev, FitState* st) const override {
    st->lambda = basisProject(fm_.basis(), ev.warped - fm_.mean(), nullptr, threads_);
    if (prior_.active()) st->lambda = prior_.shrinkAppearance(st->lambda);
  }
};

class RobustNormalisation : public Normalised {
 public:
  RobustNormalisation(const FitModel& fm, int threads, const RobustWeighting& weighting,
                      const ParameterPrior& prior)
      : Normalised(fm, threads, prior), weighting_(weighting) {}

  // E with the current lambda gives the weights; the weighted least-squares update of lambda
  // (eq. 40: (A^T W A)^-1 A^T W E), then E again.
  std::string formErrorImage(const WarpEvaluation& ev, FitState* st,
                             ErrorImage* out) const override {
    out->appearance = appearanceInstance(fm_, st->lambda, threads_);
    out->error = out->appearance - ev.warped;
    const std::string failure = weigh(fm_, weighting_, ev, out);
    if (!failure.empty()) return failure;
    Eigen::MatrixXd HA = weightedBasisGram(fm_.basis(), out->robust.outliers);
    Eigen::VectorXd g = basisProject(fm_.basis(), out->error, out->weights(), threads_);
    // lambda - delta is the update: the prior adds D to HA and D lambda to g.
    if (prior_.active())
      ParameterPrior::add(prior_.appearancePrecision(), st->lambda, 0, false, &HA, &g);
    st->lambda -= solveSymmetric(HA, g);
    out->appearance = appearanceInstance(fm_, st->lambda, threads_);
    out->error = out->appearance - ev.warped;
    return "";
  }

 private:
  const RobustWeighting& weighting_;
};

}  // namespace

std::unique_ptr<AppearancePolicy> makeAppearancePolicy(const FitModel& fm, const Params& params,
                                                       const RobustWeighting* weighting,
                                                       const ParameterPrior& prior) {
  if (algorithmInfo(params.algorithm).appearance == AppearanceHandling::kSimultaneous)
    return std::make_unique<Simultaneous>(fm, params.threads, weighting, prior);
  if (weighting)
    return std::make_unique<RobustNormalisation>(fm, params.threads, *weighting, prior);
  return std::make_unique<Projected>(fm, params.threads, prior);
}

}  // namespace aam25d
