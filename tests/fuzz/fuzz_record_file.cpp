// The model file's container (common/record_file.h decodeRecordFile) on raw bytes, as a user's
// file reaches it: header, sizes, checksum, records. A file that decodes must encode back to the
// very same bytes (the format has one spelling per content), but for the header's reserved
// uint32 at offset 28, which writers set to 0 and readers ignore (docs/model-format.md).
#include <algorithm>
#include <cstdlib>
#include <vector>

#include "common/error.h"
#include "common/model_file.h"
#include "common/record_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<uint8_t> bytes(data, data + size);
  aam25d::RecordFile file;
  try {
    file = aam25d::decodeRecordFile(bytes, "fuzz-input", aam25d::kModelMagic);
  } catch (const aam25d::Error&) {
    return 0;  // refused with a message: the expected outcome for almost every input
  }
  std::vector<uint8_t> again = aam25d::encodeRecordFile(file);
  if (again.size() != bytes.size()) std::abort();  // round trip broken
  std::copy(bytes.begin() + 28, bytes.begin() + 32, again.begin() + 28);
  if (again != bytes) std::abort();
  return 0;
}
