// The IMM/AAM-API .asf landmark reader (datasets/landmark_io.h readAsf): with the image size
// given, and without it (the host image named in the file, else an image beside it, is looked
// for; the harness's temporary folder holds none, so that path must refuse cleanly).
#include <cmath>
#include <cstdlib>

#include "common/error.h"
#include "datasets/landmark_io.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = aam25d::fuzz::writeInput(data, size, ".asf");
  try {
    const aam25d::Landmarks2D lm = aam25d::readAsf(path, cv::Size(640, 480));
    for (const auto& p : lm.points)
      if (!std::isfinite(p.x()) || !std::isfinite(p.y())) std::abort();  // documented: refused
  } catch (const aam25d::Error&) {
  }
  try {
    aam25d::readLandmarks(path, 58);
  } catch (const aam25d::Error&) {
  }
  return 0;
}
