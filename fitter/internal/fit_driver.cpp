#include "fitter/internal/fit_driver.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace aam25d {

void judgeFinalError(FitResult* result, double final_error) {
  result->error = final_error;
  if (!result->cost.empty() && result->error > kDivergenceGrowth * result->cost.front()) {
    result->status = FitStatus::kDiverged;
    result->message = "the error grew from " + std::to_string(result->cost.front()) + " to " +
                      std::to_string(result->error) + " grey levels";
  }
}

namespace {

// The largest distance between corresponding points (infinite for sizes that differ: no stop).
double maxDisplacement(const std::vector<Eigen::Vector2d>& a,
                       const std::vector<Eigen::Vector2d>& b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (a[i] - b[i]).norm());
  return worst;
}

void diverge(FitResult* result, const std::string& why) {
  result->status = FitStatus::kDiverged;
  result->message = why;
}

// The iterations: each one's named steps, until a stopping rule holds. Leaves the state the
// last step reached in `st` and the lowest-cost iterate in `best`.
void iterate(FitIteration& iteration, const Params& params, FitState* st, FitState* best,
             double* best_cost, FitResult* result) {
  int best_iteration = 0;
  std::vector<Eigen::Vector2d> previous_landmarks;
  for (int it = 0; it < params.max_iterations; ++it) {
    const std::string failure = iteration.evaluateWarp(*st);
    // The landmark test, before this iterate's error is formed: its error is what runFit
    // evaluates for the final state anyway, and iterations stays the count of updates.
    if (failure.empty() && params.landmark_tolerance_px > 0) {
      std::vector<Eigen::Vector2d> landmarks = iteration.warpLandmarks();
      if (!previous_landmarks.empty() &&
          maxDisplacement(landmarks, previous_landmarks) <= params.landmark_tolerance_px) {
        result->status = FitStatus::kConverged;
        return;
      }
      previous_landmarks = std::move(landmarks);
    }
    if (params.record_iterates) {
      std::vector<Eigen::Vector2d> landmarks = iteration.warpLandmarks();
      if (!landmarks.empty()) result->iterate_landmarks.push_back(std::move(landmarks));
    }
    if (!failure.empty()) return diverge(result, failure);
    std::string error_failure;
    const double cost = iteration.formErrorImage(st, &error_failure);
    if (!error_failure.empty()) return diverge(result, error_failure);
    result->cost.push_back(cost);
    if (cost < *best_cost) {
      *best_cost = cost;
      *best = *st;
      best_iteration = it;
    }
    const Increment increment = iteration.solveIncrement(*st);
    result->iterations = it + 1;
    if (!increment.warp.allFinite())
      return diverge(result, "the parameter update became non-finite");
    iteration.update(increment, st);
    if (increment.warp.norm() <= params.epsilon ||
        (params.stall_iterations > 0 && it - best_iteration >= params.stall_iterations)) {
      result->status = FitStatus::kConverged;
      return;
    }
  }
}

}  // namespace

FitResult runFit(FitIteration& iteration, FitState st, const Params& params) {
  FitResult result;
  result.algorithm = params.algorithm;
  result.status = FitStatus::kIterationLimit;
  FitState best = st;
  double best_cost = std::numeric_limits<double>::infinity();
  iterate(iteration, params, &st, &best, &best_cost, &result);

  // Gauss-Newton does not guarantee descent (the efficient variants least of all): when the
  // last update left the error above the best iterate's, return the best iterate instead.
  StateError final_error;
  if (result.status != FitStatus::kDiverged) {
    if (params.record_iterates) result.iterate_landmarks.push_back(iteration.landmarksOf(st));
    final_error = iteration.stateError(&st);
    if (std::isfinite(best_cost) &&
        !(final_error.failure.empty() && final_error.error <= best_cost)) {
      st = best;
      final_error = iteration.stateError(&st);
    }
  }

  iteration.describe(st, &result);
  if (result.status != FitStatus::kDiverged) {
    if (!final_error.failure.empty()) {
      diverge(&result, final_error.failure);
    } else {
      result.visible_fraction = final_error.visible_fraction;
      judgeFinalError(&result, final_error.error);
    }
  } else if (!result.cost.empty()) {
    result.error = result.cost.back();
  }
  return result;
}

}  // namespace aam25d
