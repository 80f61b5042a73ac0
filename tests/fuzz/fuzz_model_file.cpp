// The model file reader (common/model_file.h loadModel) end to end: container, records, meta
// JSON, sizes, validateModel. The harness repairs the header's payload size and CRC-32 of inputs
// that carry the magic, so mutations reach the records instead of dying at the checksum
// (fuzz_record_file covers the checksum and header checks on raw bytes).
#include <cstring>
#include <vector>

#include "common/crc32.h"
#include "common/error.h"
#include "common/model_file.h"
#include "fuzz_support.h"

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
  try {
    const aam25d::Model model = aam25d::loadModel(path);
    aam25d::validateModel(model, path);  // what loadModel returns is self-consistent
  } catch (const aam25d::Error&) {
  }
  return 0;
}
