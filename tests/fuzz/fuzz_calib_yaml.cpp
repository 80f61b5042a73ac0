// The rig calibration reader (calib/calibration_io.h readRig, readCameraIntrinsics) on OpenCV
// FileStorage text: YAML (the format we write) and, by the same parser, XML and JSON; and the
// .gz path: the input as gzip data (the inflater on arbitrary bytes) and the input gzipped (the
// same text checks after decompression).
#include <string>

#include "calib/calibration_io.h"
#include "calib/calibration_text.h"
#include "common/error.h"
#include "fuzz_support.h"

namespace {

void readBoth(const std::string& path, size_t size) {
  try {
    aam25d::readRig(path);
  } catch (const aam25d::Error&) {
  }
  try {
    aam25d::readCameraIntrinsics(path, 1 + (size % 3));
  } catch (const aam25d::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  readBoth(aam25d::fuzz::writeInput(data, size, ".yml"), size);
  const std::string raw_gz = aam25d::fuzz::writeInput(data, size, ".raw.gz");
  try {
    aam25d::readRig(raw_gz);
  } catch (const aam25d::Error&) {
  }
  const std::string packed =
      aam25d::gzipText(std::string(reinterpret_cast<const char*>(data), size));
  readBoth(aam25d::fuzz::writeInput(reinterpret_cast<const uint8_t*>(packed.data()), packed.size(),
                                    ".yml.gz"),
           size);
  return 0;
}
