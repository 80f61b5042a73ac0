#pragma once
// The fitting library's value types: the algorithms, their parameters, where a fit starts and
// what it returns. Plain data, no behaviour; fitter/algorithms.h names and describes the
// algorithms, fitter/fitter.h fits.
#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "common/camera.h"

namespace aam25d {

// The eight algorithms: {simultaneous, normalisation} x {exact, efficient} x {plain, robust};
// then the 2D AAM baselines of the paper's evaluation, for 2D models (Model::is2d): Project-Out
// inverse compositional (Matthews and Baker 2004) and Simultaneous Inverse Compositional (Gross,
// Matthews and Baker 2005); and the same two with the combined 2D+3D AAM's constraint (Xiao,
// Baker, Matthews and Kanade 2004), for 2D models that carry 3D shapes (Model::shape3d).
enum class Algorithm {
  kSfa,
  kNfa,
  kEsfa,
  kEnfa,
  kRsfa,
  kRnfa,
  kErsfa,
  kErnfa,
  kPo2d,
  kSic2d,
  kPo2d3d,
  kSic2d3d
};

// How the robust methods set the Talwar threshold sigma (eq. 32).
enum class RobustScale {
  kFraction,  // per iteration: the largest `outlier_fraction` of |E| are outliers
  kModelMad,  // per pixel, from the training-fit residuals stored in the model (MAD)
};

// The efficient algorithms' gradient (eq. 28): the paper equates the appearance gradient with
// the image gradient, which holds where the warp is a pure scaling (at the base pose), and
// fails once the face turns in the image plane (a 90-degree roll swaps x and y). kSimilarity
// (default) maps the appearance gradient through the rotation and scale of the current warp
// (the least-squares 2D similarity from the base mesh to the current landmarks); kWarped
// through each triangle's own affine piece, grad I(W(x)) = grad A(x) (dW/dx)^-1, which also
// undoes foreshortening but amplifies noise on squashed triangles; kBasePose is the paper's form
// (the frame scale alone). docs/results.md compares them.
enum class EfficientGradient { kSimilarity, kWarped, kBasePose };

// The noise model of the residual: one variance for every sample (the paper, and the
// probabilistic AAM's sigma^2), or one per sample from the training fits' residual scales
// (AppearanceModel::robust_scale), a diagonal Gaussian: a sample whose training residuals
// spread widely (a background that changes from image to image, an eye that blinks) counts
// less than one the model explains well. The fit then minimises sum_i E_i^2 / sigma_i^2.
enum class PixelNoise { kUniform, kPerSample };

// A prior weight (Params::prior_weight) the fit accepts: finite and not negative (0: no priors).
// Every front end checks its users' weights with it.
inline bool isValidPriorWeight(double weight) { return weight >= 0 && std::isfinite(weight); }

struct Params {
  Algorithm algorithm = Algorithm::kEsfa;
  int max_iterations = 40;
  // Stop when the shape/pose update is this small: ||(dp [mm], dq [rad, mm])||. The paper's
  // ||dr|| also holds lambda (grey levels), whose scale depends on the frame size.
  double epsilon = 1e-3;
  // Stop when this many iterations in a row have not lowered the lowest error reached; the fit
  // returns the lowest-error iterate in any case (fitter/internal/fit_driver.h), so the iterations
  // after it only matter when they find a lower one. The efficient algorithms' fixed point is not
  // the error's minimum: on franck.mp4 half the tracked frames ran to the limit with the error
  // 0.1-1 % above its low of the first few iterations. 8, not 5: after 5 an SFA level of experiment
  // 8's one-view synthetic fits stopped before the error fell below an earlier low, and the fit
  // ended 17 m away (franck with 8: 16.9 iterations and 19.6 ms CPU per frame, 14.3 and 16.8
  // with 5, 32.2 and 36.5 without; the same distance from dlib's points). 0: never.
  int stall_iterations = 8;
  // Stop when the last update moved no landmark by more than this (image pixels): the
  // iterations after it would refine the error, not the landmarks. 0: never. Tracked video
  // frames set it (TrackerParams::tracked_landmark_tolerance_px); a single fit does not.
  double landmark_tolerance_px = 0;
  RobustScale robust_scale = RobustScale::kFraction;
  double outlier_fraction = 0.10;  // kFraction; the paper's default, 10 %
  bool back_face_culling = true;   // robust methods: hidden triangles get zero weight
  // Robust methods: also zero the pixels that a nearer part of the mesh hides (a depth buffer
  // of the current 3D mesh). Not in the paper, which uses back-face culling alone.
  bool occlusion_test = true;
  EfficientGradient efficient_gradient = EfficientGradient::kSimilarity;
  // A fit whose mesh has more than this share of its pixels outside the image diverged.
  double max_outside_fraction = 0.5;
  // The MAP fit's prior weight w (fitter/internal/parameter_prior.h): unset = the model's (chosen
  // at build time), 0 = no priors (the paper's maximum-likelihood fit, bit for bit).
  std::optional<double> prior_weight;
  // The residual's noise model (PixelNoise). Per sample by default: it is what lets the model's
  // outline band (builder/appearance_builder.h) help where the background is alike in every
  // image without hurting where it varies (docs/results/exp7-unseen.md: IMM's unseen persons
  // within 7.5 px, a band model 76.7 % per sample, 77.2 % uniform, no band 72.8 %; the demo's
  // renders over random backgrounds with the band 100 % within 2 px per sample, 40 % uniform).
  // A model without residual scales (a 2D AAM) fits with one variance.
  PixelNoise pixel_noise = PixelNoise::kPerSample;
  // Fit the model's coarse levels first (Model::coarse_levels), coarsest first, each from the
  // previous level's result, then the finest; false: the finest alone (what the tracker does
  // from the previous frame). max_iterations applies to each level. A one-level model fits its
  // one level either way.
  bool coarse_to_fine = true;
  // Coarse to fine, non-robust algorithms: when the coarsest level's fit from every start leaves
  // more than failedFitShare (fitter/fitter.h) of the image unexplained (a wrong minimum), it is
  // fitted again from nearby starts (Fitter::fitBest) and the best goes on. False: the starts as
  // given, nothing more.
  bool restart_failed_starts = true;
  // PO 2D+3D, SIC 2D+3D: K, the weight of the constraint K ||s(r) - P(3D instance)||^2 against
  // the image error's sum of squares (fitter/internal/constraint_2d3d.h); the paper's 10^4.
  double constraint_weight = 1e4;
  int threads = 1;  // per fit; 0 = all cores
  // Keep the landmarks of every iterate in FitResult::iterate_landmarks (the RMS-versus-
  // iteration curves of the paper's figure 9b); off by default, it costs memory.
  bool record_iterates = false;
};

enum class FitStatus { kConverged, kIterationLimit, kDiverged, kNoFace };
std::string fitStatusName(FitStatus s);  // "converged", "iteration_limit", "diverged", "no_face"

// Points a landmark detector found (dlib's 68, say) that a fit keeps as soft constraints: the
// objective gains w sigma^2 sum_i ||x_(vertices_i) - points_i||^2 / sd_px^2, the MAP term of a
// Gaussian observation of those vertices, weighed like the priors
// (fitter/internal/landmark_anchors.h). The 2.5D algorithms use them; the 2D baselines ignore them.
struct LandmarkAnchors {
  std::vector<int> vertices;            // model vertex indices
  std::vector<Eigen::Vector2d> points;  // where the detector put them, image pixels
  double sd_px = 0;                     // the detector's error per point and axis, pixels
  bool empty() const { return vertices.empty(); }
};

// Where a fit starts: a rigid pose of the mean shape (PDM frame -> camera frame) and, optionally,
// shape and appearance parameters. A 2D model starts from `similarity` instead of `pose`.
struct InitialEstimate {
  RigidTransform pose;     // PDM frame -> camera frame, i.e. base pose composed with T_AAM
  Eigen::VectorXd p;       // empty: the mean shape
  Eigen::VectorXd lambda;  // empty: the mean appearance (m + 2 entries otherwise)
  Eigen::Vector4d similarity = Eigen::Vector4d::Zero();  // 2D models: q of N(x; q)
  LandmarkAnchors anchors = {};  // none: the image alone places the landmarks

  static InitialEstimate fromPose(const RigidTransform& pose) { return {pose, {}, {}}; }
  static InitialEstimate fromSimilarity(const Eigen::Vector4d& q) {
    InitialEstimate e;
    e.similarity = q;
    return e;
  }
};

struct HeadPose {
  RigidTransform pdm_to_camera;  // R, t (mm): the PDM frame in the camera frame
  // Degrees, R = Ry(yaw) * Rx(pitch) * Rz(roll) in OpenCV camera axes; a face looking straight
  // at the camera with the PDM frame's axes along the camera's has all three zero.
  double yaw = 0, pitch = 0, roll = 0;
};

struct FitResult {
  FitStatus status = FitStatus::kDiverged;
  Algorithm algorithm = Algorithm::kEsfa;
  Eigen::VectorXd p;  // n shape parameters
  // The accumulated pose of eq. 1 in the PDM frame, as the rigid motion T with
  // s0 + s_psi = T(s0): q = (rotation vector w, translation t). Each iteration's increment
  // (the linear q of eqs. 5-6) is folded into it exactly, so q itself is the total pose offset.
  Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::VectorXd s_psi;  // 3v pose offset of eq. 7 (PDM frame, mm); empty for 2D models
  Eigen::Vector4d similarity = Eigen::Vector4d::Zero();  // 2D models: q of N(x; q)
  Eigen::VectorXd lambda;  // m + 2 appearance parameters (modes, then gain and offset)
  // PO 2D+3D, SIC 2D+3D: the 3D shape parameters and the weak-perspective scale (image pixels
  // per unit of Model::shape3d); shape_camera then holds the 3D instance in the camera's axes
  // at that scale (pixels, up to the unknown depth), head_pose its rotation. Empty / 0 otherwise.
  Eigen::VectorXd p3d;
  double weak_perspective_scale = 0;
  std::vector<Eigen::Vector2d> landmarks;  // v projected landmarks (image pixels)
  Eigen::Matrix3Xd shape_camera;  // 3 x v: the 3D shape in the camera frame, mm (2D: 3 x 0)
  HeadPose head_pose;             // 2D models: roll only (the similarity's rotation)
  int iterations = 0;             // all levels together
  // The iterations of each level of a coarse-to-fine fit, coarsest first (one entry for a
  // one-level fit).
  std::vector<int> level_iterations;
  // Final RMS of the error image, in the model's feature units (grey levels for a grey model;
  // common/features.h); with PixelNoise::kPerSample of the whitened error image (weights of mean
  // one, so of the same order, but an error on the face's steady samples reads larger).
  double error = 0;
  std::vector<double> cost;     // RMS of the error image at each iteration (before update),
                                // the levels one after the other
  double visible_fraction = 1;  // robust methods: share of samples with non-zero weight
  std::string message;          // why the fit diverged, when it did
  // Params::record_iterates: the landmarks of the start and of every iterate after it (the
  // last entry is the state the fit ended in before the best-iterate rule).
  std::vector<std::vector<Eigen::Vector2d>> iterate_landmarks;
};

}  // namespace aam25d
