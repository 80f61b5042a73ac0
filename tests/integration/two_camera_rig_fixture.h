#pragma once
// The small synthetic stereo rig of the build's bad-input tests: two 320x240 cameras (f = 800
// px), the second 120 mm to the right and turned 0.2 rad about the vertical.
#include "common/rig.h"

namespace aam25d::test {

Rig twoCameraRig();

}  // namespace aam25d::test
