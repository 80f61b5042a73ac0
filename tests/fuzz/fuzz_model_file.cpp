// The model file reader (common/model_file.h loadModel) end to end: container, records, meta
// JSON, sizes, validateModel; then what the reader accepts is used: a Fitter is built from it
// (its texture frame rasterised, the fit model precomputed) and fits a blank image of the
// model's camera size for two iterations (skipped above 2^20 camera pixels, to stay fast). The
// harness repairs the header's payload size and CRC-32 of inputs that carry the magic, so
// mutations reach the records instead of dying at the checksum (fuzz_record_file covers the
// checksum and header checks on raw bytes).
#include <cstring>
#include <opencv2/core.hpp>
#include <vector>

#include "common/crc32.h"
#include "common/error.h"
#include "common/model_file.h"
#include "fitter/fitter.h"
#include "fuzz_support.h"

namespace {

void fitOnce(const aam25d::Model& model) {
  aam25d::Params params;
  params.algorithm = model.is2d() ? aam25d::Algorithm::kPo2d : aam25d::Algorithm::kSfa;
  params.max_iterations = 2;
  const aam25d::Fitter fitter(model, params);
  const aam25d::Camera& camera = model.camera;
  if (static_cast<long>(camera.width) * camera.height > (1L << 20)) return;
  const cv::Mat blank(camera.height, camera.width, CV_8UC1, cv::Scalar(128));
  fitter.fit(blank, aam25d::InitialEstimate::fromPose(model.base_pose));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  constexpr size_t kHeader = 32;
  if (size >= kHeader && std::memcmp(data, aam25d::kModelMagic, 8) == 0) {
    const uint64_t payload = size - kHeader;
    const uint32_t crc = aam25d::crc32(bytes.data() + kHeader, payload);
    std::memcpy(bytes.data() + 16, &payload, 8);
    std::memcpy(bytes.data() + 24, &crc, 4);
  }
  const std::string path = aam25d::fuzz::writeInput(bytes.data(), bytes.size(), ".aam25d");
  aam25d::Model model;
  try {
    model = aam25d::loadModel(path);
    aam25d::validateModel(model, path);  // what loadModel returns is self-consistent
  } catch (const aam25d::Error&) {
    return 0;
  }
  try {
    fitOnce(model);
  } catch (const aam25d::Error&) {  // e.g. a shape-only model has nothing to fit with
  }
  return 0;
}
