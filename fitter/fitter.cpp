#include "fitter/fitter.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/model_levels.h"
#include "common/warp.h"
#include "common/warp_jacobian.h"
#include "fitter/internal/constraint_2d3d.h"
#include "fitter/internal/fit_driver.h"
#include "fitter/internal/fit_model.h"
#include "fitter/internal/gradient_policy.h"
#include "fitter/internal/inverse_compositional.h"
#include "fitter/internal/iteration_25d.h"
#include "fitter/internal/parameter_prior.h"
#include "fitter/internal/pose.h"
#include "fitter/internal/shape2d.h"

namespace aam25d {
namespace {

void requireCameraSize(const Model& model, const cv::Mat& image) {
  if (image.cols != model.camera.width || image.rows != model.camera.height)
    throw Error("the image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                " but the model's camera is " + std::to_string(model.camera.width) + "x" +
                std::to_string(model.camera.height));
}

// The state a fit starts from: the mean shape and appearance where `start` gives none, the pose
// offset T_AAM = T0^-1 T_init (eq. 47) or the 2D similarity.
FitState initialState(const FitModel& fm, const InitialEstimate& start, Algorithm algorithm) {
  const int n = fm.shapeCount(), M = fm.appearanceCount();
  FitState st;
  st.p = start.p.size() ? start.p : Eigen::VectorXd::Zero(n);
  st.lambda = start.lambda.size() ? fm.lambdaFromModel(start.lambda) : Eigen::VectorXd::Zero(M);
  if (st.p.size() != n || st.lambda.size() != M)
    throw Error("the initial estimate has " + std::to_string(st.p.size()) + " shape and " +
                std::to_string(st.lambda.size()) + " appearance parameters; the model has " +
                std::to_string(n) + " and " + std::to_string(M));
  st.offset = fm.model().base_pose.inverse() * start.pose;
  st.similarity = start.similarity;
  if (uses3dConstraint(algorithm)) {  // the 3D instance nearest to the start's 2D shape
    const Shape3dState s3 = fitShape3dToPoints(
        fm.model().shape3d, shapeInstance2d(fm.model().pdm2d, st.p, st.similarity));
    st.p3d = s3.p3;
    st.camera3d = s3.camera;
  }
  return st;
}

// `p` cut to, or padded with zeros to, `n` shape parameters (empty stays empty: the mean shape).
Eigen::VectorXd resizedShape(const Eigen::VectorXd& p, int n) {
  if (p.size() == 0) return p;
  Eigen::VectorXd out = Eigen::VectorXd::Zero(n);
  const Eigen::Index kept = std::min<Eigen::Index>(n, p.size());
  out.head(kept) = p.head(kept);
  return out;
}

// A coarse level's shape `level_p` followed by the start's values of the modes the level lacks
// (a start fitted to another landmarker's points knows them; the mean shape's are zero).
Eigen::VectorXd withStartModes(const Eigen::VectorXd& level_p, const Eigen::VectorXd& start_p) {
  if (start_p.size() <= level_p.size()) return level_p;
  Eigen::VectorXd out = start_p;
  out.head(level_p.size()) = level_p;
  return out;
}

// One level's fit of the level's feature image (FitModel::featuresOf of the image smoothed for
// the level), which the caller computes once for every start it fits there.
FitResult fitLevel(const FitModel& fm, const Params& params, const cv::Mat& features,
                   const InitialEstimate& start) {
  const FitState st = initialState(fm, start, params.algorithm);
  // The constructor checked that the algorithm's family matches the model.
  const std::unique_ptr<FitIteration> iteration =
      algorithmInfo(params.algorithm).family == AlgorithmFamily::kInverseCompositional2d
          ? makeIteration2d(fm, params, features)
          : makeIteration25d(fm, params, features, start.anchors);
  FitResult r = runFit(*iteration, st, params);
  r.lambda = fm.lambdaToModel(r.lambda);
  return r;
}

// How much of the image the model leaves unexplained where `r` ended: the RMS of the error image
// over the RMS of the sampled texture about its own mean (the square root of 1 - R^2). Free of
// the image's contrast, so that a flat or dim patch, whose error is small only because little
// varies there, does not beat a face. Infinite for a fit that failed. `features`: the level's
// feature image (FitModel::featuresOf), computed once for every start.
double unexplainedShare(const FitModel& level, const cv::Mat& features, const FitResult& r) {
  if (r.status == FitStatus::kDiverged || r.status == FitStatus::kNoFace) return INFINITY;
  return level.model().is2d()
             ? unexplainedShare2d(level, features, r.p, r.similarity)
             : unexplainedShare25d(level, features, r.p, r.head_pose.pdm_to_camera);
}

// The starts a failed first level is fitted again from: the mean shape at `start`'s place,
// and there moved by 15 % of the face's width left, right, up and down, and 10 % nearer and
// farther (a detection's errors: its box off by a fraction of its width, its size by 10 %).
std::vector<InitialEstimate> nearbyStarts(const Model& model, const InitialEstimate& start) {
  InitialEstimate mean = start;
  mean.p.resize(0);
  mean.lambda.resize(0);
  std::vector<InitialEstimate> out = {mean};
  const double shift = 0.15, nearer = 0.9, farther = 1.1;
  const Eigen::Vector2d directions[] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  if (model.is2d()) {
    const ShapeModel2D& pdm = model.pdm2d;
    const Similarity2d N = similarityOf(pdm, start.similarity);
    const int v = pdm.vertexCount();
    const Eigen::VectorXd xs = pdm.s0.head(v), ys = pdm.s0.tail(v);
    const double width = std::sqrt(N.A.determinant()) * (xs.maxCoeff() - xs.minCoeff());
    const Eigen::Vector2d centre0(xs.mean(), ys.mean());
    for (const Eigen::Vector2d& d : directions) {
      Similarity2d moved = N;
      moved.t += shift * width * d;
      out.push_back(mean);
      out.back().similarity = similarityParameters(pdm, moved);
    }
    for (const double f : {1 / nearer, 1 / farther}) {  // nearer: larger in the image
      Similarity2d scaled = N;
      scaled.A = f * N.A;
      scaled.t = N.apply(centre0) - scaled.A * centre0;
      out.push_back(mean);
      out.back().similarity = similarityParameters(pdm, scaled);
    }
    return out;
  }
  const int v = model.pdm.vertexCount();
  const Eigen::VectorXd xs = model.pdm.s0.head(v);
  const double width = xs.maxCoeff() - xs.minCoeff();  // mm
  for (const Eigen::Vector2d& d : directions) {
    out.push_back(mean);
    out.back().pose.t.head<2>() += shift * width * d;
  }
  for (const double f : {nearer, farther}) {  // along the ray: the same place, another size
    out.push_back(mean);
    out.back().pose.t *= f;
  }
  return out;
}

}  // namespace

Fitter::Fitter(Model model, Params params)
    : Fitter(std::make_shared<const FitModel>(std::move(model), params.pixel_noise), params) {}

Fitter::Fitter(std::shared_ptr<const FitModel> fit_model, Params params)
    : fit_model_(std::move(fit_model)), params_(params) {
  if (!fit_model_) throw Error("Fitter: no model");
  if (params_.max_iterations < 1 || params_.max_iterations > 10000)
    throw Error("Fitter: max_iterations must be in 1..10000");
  if (!(params_.epsilon >= 0)) throw Error("Fitter: epsilon must be >= 0");
  if (params_.stall_iterations < 0) throw Error("Fitter: stall_iterations must be >= 0");
  if (!(params_.outlier_fraction >= 0 && params_.outlier_fraction < 1))
    throw Error("Fitter: the outlier fraction must be in [0, 1)");
  if (params_.prior_weight && !isValidPriorWeight(*params_.prior_weight))
    throw Error("Fitter: the prior weight must be finite and not negative");
  if (isRobust(params_.algorithm) && params_.robust_scale == RobustScale::kModelMad &&
      fit_model_->madScale().size() == 0)
    throw Error(
        "the model holds no robust scale estimates (MAD of training fits); rebuild it "
        "with this version of aam25d-build, or use --robust-scale fraction:0.1");
  const bool model_2d = fit_model_->model().is2d();
  if (model_2d != is2dAlgorithm(params_.algorithm))
    throw Error(model_2d ? "this is a 2D AAM: fit it with " +
                               algorithmNames(AlgorithmFamily::kInverseCompositional2d) + ", not " +
                               algorithmName(params_.algorithm)
                         : "this is a 2.5D model: " + algorithmName(params_.algorithm) +
                               " fits 2D AAMs (aam25d-build --2d) only");
  if (uses3dConstraint(params_.algorithm) && !fit_model_->model().has3dShapeFor2d())
    throw Error("this 2D AAM holds no 3D shape model, which " + algorithmName(params_.algorithm) +
                " constrains its shape with: build it with aam25d-build --2d DIR --nrsfm (or "
                "--pdm3d MODEL)");
  if (uses3dConstraint(params_.algorithm) &&
      !(params_.constraint_weight > 0 && std::isfinite(params_.constraint_weight)))
    throw Error("Fitter: the 2D+3D constraint weight must be positive and finite");
}

FitResult Fitter::describe(const cv::Mat& image, const InitialEstimate& at) const {
  const FitModel& fm = *fit_model_;
  FitResult r;
  if (fm.model().is2d()) {
    r = describe2d(fm, image, at);
  } else {
    requireCameraSize(fm.model(), image);
    const Eigen::VectorXd p = at.p.size() ? at.p : Eigen::VectorXd::Zero(fm.shapeCount());
    if (p.size() != fm.shapeCount()) throw Error("describe: wrong number of shape parameters");
    r = describe25d(fm, fm.featuresOf(toGreyFloat(image)), p, at.pose);
  }
  r.lambda = fm.lambdaToModel(r.lambda);
  return r;
}

void Fitter::precompute() const {
  std::vector<const FitModel*> levels = {fit_model_.get()};
  if (params_.coarse_to_fine)
    for (const std::shared_ptr<const FitModel>& l : fit_model_->coarseLevels())
      levels.push_back(l.get());
  for (const FitModel* fm : levels) {
    if (is2dAlgorithm(params_.algorithm))
      precompute2d(*fm, params_);
    else
      precomputeGradientCoupling(*fm, params_);
  }
}

const Model& Fitter::model() const { return fit_model_->model(); }

// A coarse-to-fine fit under way: where the next level starts and what the levels so far did.
struct Fitter::LevelChain {
  InitialEstimate start;  // the fit's own start (its lambda and anchors)
  InitialEstimate next;   // the next level's start
  FitResult coarse;       // the coarse levels' iterations, costs and iterates so far
  FitResult last;         // the result of the last level run
};

std::vector<const FitModel*> Fitter::levelsToFit() const {
  std::vector<const FitModel*> levels;
  if (params_.coarse_to_fine)
    for (const std::shared_ptr<const FitModel>& l : fit_model_->coarseLevels())
      levels.push_back(l.get());
  levels.push_back(fit_model_.get());
  return levels;
}

Fitter::LevelChain Fitter::startChain(const InitialEstimate& start) const {
  LevelChain c;
  c.start = start;
  c.next = start;
  // The appearance parameters belong to one level's basis: the start's lambda is the finest's.
  if (levelsToFit().size() > 1) c.next.lambda.resize(0);
  return c;
}

// Coarse to fine: each level starts from the pose and shape of the one below it (the shape
// parameters the level lacks at the start's values). A coarse level that diverges passes its own
// start on.
void Fitter::fitNextLevel(const FitModel& level, const cv::Mat& features, LevelChain* c) const {
  const FitModel& fm = *fit_model_;
  if (&level == &fm) {
    if (c->coarse.level_iterations.empty()) {  // a one-level fit: the start as given
      c->last = fitLevel(fm, params_, features, c->next);
      return;
    }
    InitialEstimate finest_start = c->next;
    finest_start.p = resizedShape(c->next.p, fm.shapeCount());
    finest_start.lambda = c->start.lambda;
    c->last = fitLevel(fm, params_, features, finest_start);
    return;
  }
  Params level_params = params_;
  // The same balance of prior and data at every level: the data term sums over the level's
  // pixels, so the weight scales with their number.
  level_params.prior_weight =
      priorWeight(fm.model(), params_) * level.pixelCount() / fm.pixelCount();
  if (level.madScale().size() == 0) level_params.robust_scale = RobustScale::kFraction;
  // 2D+3D: a coarse level keeps only the first 2D shape modes, which cannot follow the
  // projections of the 3D shapes (the constraint then pulls the fit off the face: PO 2D+3D 6
  // and SIC 2D+3D 9 of the 16 renders of tests/fitter/aam2d3d_test.cpp converged with it at
  // every level, 16 and 16 without it at the coarse ones); such a level fits the 2D AAM alone.
  if (uses3dConstraint(params_.algorithm) && level.shapeCount() < fm.shapeCount())
    level_params.algorithm =
        params_.algorithm == Algorithm::kPo2d3d ? Algorithm::kPo2d : Algorithm::kSic2d;
  InitialEstimate level_start = c->next;
  level_start.p = resizedShape(c->next.p, level.shapeCount());
  c->last = fitLevel(level, level_params, features, level_start);
  const FitResult& r = c->last;
  c->coarse.iterations += r.iterations;
  c->coarse.level_iterations.push_back(r.iterations);
  c->coarse.cost.insert(c->coarse.cost.end(), r.cost.begin(), r.cost.end());
  c->coarse.iterate_landmarks.insert(c->coarse.iterate_landmarks.end(), r.iterate_landmarks.begin(),
                                     r.iterate_landmarks.end());
  if (r.status == FitStatus::kDiverged || r.status == FitStatus::kNoFace) return;
  c->next = {r.head_pose.pdm_to_camera, withStartModes(r.p, c->start.p), {}};
  c->next.similarity = r.similarity;
  c->next.anchors = c->start.anchors;
}

FitResult Fitter::finishChain(LevelChain* c) const {
  FitResult r = std::move(c->last);
  r.level_iterations = c->coarse.level_iterations;
  r.level_iterations.push_back(r.iterations);
  r.iterations += c->coarse.iterations;
  r.cost.insert(r.cost.begin(), c->coarse.cost.begin(), c->coarse.cost.end());
  r.iterate_landmarks.insert(r.iterate_landmarks.begin(), c->coarse.iterate_landmarks.begin(),
                             c->coarse.iterate_landmarks.end());
  return r;
}

double failedFitShare(FeatureType features) {
  return features == FeatureType::kGrey ? kFailedFitShare : kFailedFeatureFitShare;
}

FitResult Fitter::fit(const cv::Mat& image, const InitialEstimate& start) const {
  return fitBest(image, {start}, nullptr);
}

FitResult Fitter::fitBest(const cv::Mat& image, const std::vector<InitialEstimate>& starts,
                          FitChoice* choice) const {
  if (starts.empty()) throw Error("Fitter::fitBest: no start");
  const FitModel& fm = *fit_model_;
  if (!fm.model().is2d()) requireCameraSize(fm.model(), image);
  const cv::Mat grey = toGreyFloat(image);
  const std::vector<const FitModel*> levels = levelsToFit();
  const auto levelFeatures = [&](const FitModel* level) {
    return level->featuresOf(level == &fm ? grey : levelImage(grey, level->imageBlur()));
  };
  // Every start through the first level; the one whose fit there leaves the least of the image
  // unexplained goes on alone (at the coarsest level a start costs a tenth of a fit or less).
  const cv::Mat first_features = levelFeatures(levels[0]);
  // Not for the robust algorithms: an occluder is unexplained by design, so their right fits of
  // occluded faces read as failed (the occluded-quarter test of fitter_robust_test.cpp restarted
  // every ERSFA fit, 2.3 times the time, 48 instead of 49 of 50 converged).
  const bool may_restart =
      params_.restart_failed_starts && levels.size() > 1 && !isRobust(params_.algorithm);
  const bool score = choice || starts.size() > 1 || may_restart;
  std::vector<LevelChain> chains;
  std::vector<double> shares;
  size_t best = 0;
  for (size_t i = 0; i < starts.size(); ++i) {
    chains.push_back(startChain(starts[i]));
    fitNextLevel(*levels[0], first_features, &chains[i]);
    if (!score) break;
    shares.push_back(unexplainedShare(*levels[0], first_features, chains[i].last));
    if (shares[i] < shares[best]) best = i;
  }
  FitChoice chosen;
  chosen.index = best;
  if (score) chosen.share = shares[best];
  // Caught in a wrong minimum already at the coarsest level (the fitter tests' renders from
  // starts three times the usual distance: 9 of 50, each 25-45 px off; from poses 10 % off,
  // 14 of 50): the same level again from nearby, the best of all going on.
  size_t chain = best;
  if (may_restart && shares[best] > failedFitShare(fm.model().features)) {
    for (const InitialEstimate& s : nearbyStarts(fm.model(), starts[best])) {
      LevelChain c = startChain(s);  // the mean appearance too; the anchors kept
      fitNextLevel(*levels[0], first_features, &c);
      const double share = unexplainedShare(*levels[0], first_features, c.last);
      ++chosen.restarts;
      if (share < chosen.share) {
        chosen.share = share;
        chosen.restarted = true;
        chains.push_back(std::move(c));
        chain = chains.size() - 1;
      }
    }
  }
  chosen.shares = std::move(shares);
  if (choice) *choice = chosen;
  LevelChain& c = chains[chain];
  for (size_t k = 1; k < levels.size(); ++k) fitNextLevel(*levels[k], levelFeatures(levels[k]), &c);
  return finishChain(&c);
}

}  // namespace aam25d
