#pragma once
// A last check before a model is written: a reconstruction without depth information (e.g.
// nearly frontal views given as a multiview set) can converge to a face kilometres wide and far
// away that still reprojects well. Such a model is refused instead of written.
#include <string>

#include "common/model.h"

namespace aam25d {

// Empty when the model looks like a human face in front of its camera; otherwise why not: the
// base pose depth outside 50 mm - 20 m, or a mean inter-pupillary distance (where the scheme
// knows the eyes) outside 30-120 mm.
std::string implausibleFaceReason(const Model& model);

}  // namespace aam25d
