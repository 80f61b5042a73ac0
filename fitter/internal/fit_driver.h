#pragma once
// The one Gauss-Newton driver every algorithm runs on. An algorithm is a FitIteration: the
// named steps of one iteration, built once per fit from the algorithm's row of the table
// (fitter/algorithms.h) and the policies it names. The driver owns what all of them share:
// the loop, the stopping rules, the best-iterate rule and the end-of-fit divergence rule.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/scaled_orthographic.h"
#include "fitter/types.h"

namespace aam25d {

// What one fit iterates on (never stored in the model or the fitter).
struct FitState {
  Eigen::VectorXd p;      // shape parameters
  RigidTransform offset;  // 2.5D: the pose offset T_AAM as a rigid motion of the PDM frame
  Eigen::Vector4d similarity = Eigen::Vector4d::Zero();  // 2D: q of N(x; q)
  Eigen::VectorXd lambda;  // appearance parameters (modes, then gain and offset)
  // 2D+3D: the 3D shape and its weak-perspective camera (fitter/internal/constraint_2d3d.h); set by the
  // iteration from the 2D start when empty.
  Eigen::VectorXd p3d;
  ScaledOrthographic camera3d;
};

// An iteration's increment: the warp's parameters (shape and pose, or shape and similarity),
// which the stopping rules test, and the appearance's (empty when lambda is not solved for).
struct Increment {
  Eigen::VectorXd warp;
  Eigen::VectorXd appearance;
};

// The error a result reports for a state (see FitIteration::stateError).
struct StateError {
  std::string failure;  // non-empty: the state is unusable (behind the camera, off the image)
  double error = 0;     // RMS of the error image, grey levels
  double visible_fraction = 1;
};

class FitIteration {
 public:
  virtual ~FitIteration() = default;
  // Step 1: the warp at `state`: the mesh, the image sampled under it. Returns why the state
  // cannot be used, or an empty string.
  virtual std::string evaluateWarp(const FitState& state) = 0;
  // The landmarks of the last evaluated warp (empty when it failed before projecting).
  virtual std::vector<Eigen::Vector2d> warpLandmarks() const = 0;
  // Step 2: the error image at the evaluated warp, with its weights where the algorithm has
  // them; it may update lambda (the normalisation algorithms). Returns the iteration's cost (the
  // RMS the best-iterate rule compares) or sets `failure`.
  virtual double formErrorImage(FitState* state, std::string* failure) = 0;
  // Steps 3-5: gradient, normal equations, solve.
  virtual Increment solveIncrement(const FitState& state) = 0;
  // Step 6: fold the increment into the state.
  virtual void update(const Increment& increment, FitState* state) const = 0;

  // The error of `state` as the result reports it, evaluated afresh (the normalisation
  // algorithms project lambda for the state's geometry first, hence not const).
  virtual StateError stateError(FitState* state) = 0;
  virtual std::vector<Eigen::Vector2d> landmarksOf(const FitState& state) const = 0;
  // Fills the result's parameters, landmarks, 3D shape and head pose for `state`.
  virtual void describe(const FitState& state, FitResult* result) const = 0;
};

// Runs `iteration` from `start` under `params` (max_iterations, epsilon, stall_iterations,
// landmark_tolerance_px, record_iterates). Converged: the update fell below epsilon,
// stall_iterations iterations in a row did not lower the lowest error, or the last update moved
// no landmark by more than landmark_tolerance_px.
FitResult runFit(FitIteration& iteration, FitState start, const Params& params);

// A final error this many times the first iteration's cost marks a diverged fit: Gauss-Newton
// can walk away from a poor start without ever leaving the image.
inline constexpr double kDivergenceGrowth = 1.25;

// Sets result->error to `final_error` and marks the fit diverged when that exceeds
// kDivergenceGrowth times the first iteration's cost.
void judgeFinalError(FitResult* result, double final_error);

}  // namespace aam25d
