#pragma once
// A valid three-point shape-only model (one mode, one triangle), for the tool tests that need a
// model file but no real build.
#include "common/model.h"

namespace aam25d::test {

Model smallShapeModel();

}  // namespace aam25d::test
