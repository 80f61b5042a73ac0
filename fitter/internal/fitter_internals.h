#pragma once
// The library's own access to a Fitter's precomputed model (FitModel), which the public header
// keeps private: fitters that share one FitModel (the tracker's, the builder's held-out fits)
// and the tests and benchmarks that look inside it.
#include <memory>

#include "fitter/fitter.h"
#include "fitter/internal/fit_model.h"

namespace aam25d {

struct FitterInternals {
  // A Fitter over a shared FitModel: it fits with the noise model the FitModel was built with
  // (params.pixel_noise is not consulted).
  static Fitter sharing(std::shared_ptr<const FitModel> fit_model, const Params& params) {
    return Fitter(std::move(fit_model), params);
  }
  static std::shared_ptr<const FitModel> fitModel(const Fitter& fitter) {
    return fitter.fit_model_;
  }
};

}  // namespace aam25d
