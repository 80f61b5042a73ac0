#pragma once
// The end-of-fit rule every algorithm (2.5D and 2D) shares: Gauss-Newton can walk away from a
// poor start without ever leaving the image, so a fit that ends with a larger error than it
// started with has diverged, whatever its step sizes.
#include <string>

#include "fitter/fitter.h"

namespace aam25d {

// A final error this many times the first iteration's marks a diverged fit.
inline constexpr double kDivergenceGrowth = 1.25;

// Sets result->error to `final_error` and marks the fit diverged when that exceeds
// kDivergenceGrowth times the first iteration's cost.
inline void judgeFinalError(FitResult* result, double final_error) {
  result->error = final_error;
  if (!result->cost.empty() && result->error > kDivergenceGrowth * result->cost.front()) {
    result->status = FitStatus::kDiverged;
    result->message = "the error grew from " + std::to_string(result->cost.front()) + " to " +
                      std::to_string(result->error) + " grey levels";
  }
}

}  // namespace aam25d
