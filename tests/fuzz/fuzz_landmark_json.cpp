// The .json landmark reader (datasets/landmark_io.h readLandmarksJson), through readLandmarks'
// dispatch by extension and with a point count to check against.
#include <cmath>
#include <cstdlib>

#include "common/error.h"
#include "datasets/landmark_io.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = aam25d::fuzz::writeInput(data, size, ".json");
  try {
    const aam25d::Landmarks2D lm = aam25d::readLandmarksJson(path);
    for (const auto& p : lm.points)
      if (!std::isfinite(p.x()) || !std::isfinite(p.y())) std::abort();  // documented: refused
  } catch (const aam25d::Error&) {
  }
  try {
    aam25d::readLandmarks(path, 68);
  } catch (const aam25d::Error&) {
  }
  return 0;
}
