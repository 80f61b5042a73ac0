// The rig calibration reader (calib/calibration_io.h readRig, readCameraIntrinsics) on OpenCV
// FileStorage text: YAML (the format we write) and, by the same parser, XML and JSON.
#include "calib/calibration_io.h"
#include "common/error.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = aam25d::fuzz::writeInput(data, size, ".yml");
  try {
    aam25d::readRig(path);
  } catch (const aam25d::Error&) {
  }
  try {
    aam25d::readCameraIntrinsics(path, 1 + (size % 3));
  } catch (const aam25d::Error&) {
  }
  return 0;
}
