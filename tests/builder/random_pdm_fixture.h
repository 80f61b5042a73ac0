#pragma once
// A face-sized random metric PDM for the builder's fitting tests.
#include <random>

#include "common/model.h"

namespace aam25d::test {

// v points on a curved patch (about 140 x 160 mm, 60 mm deep) and n random modes made
// orthogonal to the mean's similarity motions, as a GPA-built PDM is (so that shape and pose
// are not ambiguous); mode variances (20 / (j + 1))^2 mm^2.
ShapeModel randomPdm(std::mt19937& rng, int v, int n);

}  // namespace aam25d::test
