#pragma once
// Helpers shared by the libFuzzer targets (docs/fuzzing.md).
//
// Contract of every target: a reader given any bytes returns a value or throws aam25d::Error (the
// one documented rejection). Anything else -- a crash, a sanitizer report, a leak, another
// exception type escaping (libFuzzer reports it as a deadly signal through std::terminate), a
// hang (-timeout) or an allocation beyond -rss_limit_mb -- is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

namespace aam25d::fuzz {

// Writes the input to a per-process file ending in `extension` (e.g. ".pts") under $TMPDIR
// (default /tmp; scripts/fuzz.sh points it at /dev/shm when it can) and returns its path. The
// file is reused by every input of the process and removed at exit.
std::string writeInput(const uint8_t* data, size_t size, const std::string& extension);

// Consumes fixed-size numbers from the front of the input; zeros once it is exhausted.
class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  uint8_t u8();
  uint16_t u16();
  double f64();  // the raw bit pattern: NaN, Inf and subnormals included
  size_t remaining() const { return size_; }
  const uint8_t* rest() const { return data_; }

 private:
  const uint8_t* data_;
  size_t size_;
};

}  // namespace aam25d::fuzz
