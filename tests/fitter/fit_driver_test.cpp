#include "fitter/internal/fit_driver.h"

#include <gtest/gtest.h>

#include <vector>

namespace aam25d {
namespace {

// A one-parameter iteration whose cost at step k is the script's k-th value (the last one
// repeated), whose state p(0) counts the updates, and whose increment stays above epsilon.
class ScriptedIteration : public FitIteration {
 public:
  explicit ScriptedIteration(std::vector<double> costs) : costs_(std::move(costs)) {}
  std::string evaluateWarp(const FitState&) override { return ""; }
  std::vector<Eigen::Vector2d> warpLandmarks() const override { return {}; }
  double formErrorImage(FitState* state, std::string*) override {
    const size_t k = static_cast<size_t>(state->p(0));
    return costs_[std::min(k, costs_.size() - 1)];
  }
  Increment solveIncrement(const FitState&) override {
    Increment inc;
    inc.warp = Eigen::VectorXd::Constant(1, 1.0);
    return inc;
  }
  void update(const Increment& inc, FitState* state) const override { state->p += inc.warp; }
  StateError stateError(FitState* state) override {
    std::string unused;
    StateError e;
    e.error = formErrorImage(state, &unused);
    return e;
  }
  std::vector<Eigen::Vector2d> landmarksOf(const FitState&) const override { return {}; }
  void describe(const FitState& state, FitResult* result) const override { result->p = state.p; }

 private:
  std::vector<double> costs_;
};

FitState start() {
  FitState s;
  s.p = Eigen::VectorXd::Zero(1);
  return s;
}

// The error falls for three iterations and then creeps up: with stall_iterations 5 the fit
// stops 5 iterations after its lowest error, converged, and returns that iterate; without the
// rule it runs to the limit and returns the same iterate.
TEST(FitDriver, StopsWhenTheErrorHasStoppedFalling) {
  std::vector<double> costs = {10, 8, 7, 6.5};
  for (int k = 0; k < 60; ++k) costs.push_back(6.6 + 0.001 * k);
  Params params;
  params.max_iterations = 40;
  params.stall_iterations = 5;
  ScriptedIteration stalls(costs);
  const FitResult r = runFit(stalls, start(), params);
  EXPECT_EQ(r.status, FitStatus::kConverged);
  EXPECT_EQ(r.iterations, 3 + 5 + 1);  // the lowest at iteration 3 (0-based), then 5 more
  EXPECT_EQ(r.p(0), 3);                // the lowest-error iterate
  EXPECT_DOUBLE_EQ(r.error, 6.5);
  params.stall_iterations = 0;
  ScriptedIteration runs(costs);
  const FitResult full = runFit(runs, start(), params);
  EXPECT_EQ(full.status, FitStatus::kIterationLimit);
  EXPECT_EQ(full.iterations, 40);
  EXPECT_EQ(full.p(0), 3);
}

// A new low after a rise inside the window keeps the fit going.
TEST(FitDriver, ANewLowWithinTheWindowKeepsItGoing) {
  const std::vector<double> costs = {10, 9, 9.5, 9.6, 9.7, 9.8, 8, 8.1, 8.2, 8.3, 8.4, 8.5, 8.6};
  Params params;
  params.max_iterations = 40;
  params.stall_iterations = 5;
  ScriptedIteration it(costs);
  const FitResult r = runFit(it, start(), params);
  EXPECT_EQ(r.status, FitStatus::kConverged);
  EXPECT_EQ(r.p(0), 6);
  EXPECT_EQ(r.iterations, 6 + 5 + 1);
}

}  // namespace
}  // namespace aam25d
