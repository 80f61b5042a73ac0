#pragma once
// aam25d-fit's images: each fitted from its start (the automatic start or its landmark file)
// through the fitter of its size, its .pts, JSON and overlay written as it finishes.
#include <vector>

#include "fitter/tools/fit_context.h"
#include "fitter/tools/fit_inputs.h"
#include "fitter/tools/fit_summary.h"

namespace aam25d {

// `single`: one image given as such, where no face is an error (in a folder it is a status).
void fitImages(FitContext& ctx, const std::vector<const Input*>& images, bool single,
               Summary* summary);

}  // namespace aam25d
