#include "fuzz_support.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>

namespace aam25d::fuzz {

namespace {

struct TempFiles {
  std::map<std::string, std::string> paths;  // extension -> path
  ~TempFiles() {
    for (const auto& [ext, path] : paths) std::remove(path.c_str());
  }
};

TempFiles& tempFiles() {
  static TempFiles files;
  return files;
}

}  // namespace

std::string writeInput(const uint8_t* data, size_t size, const std::string& extension) {
  std::string& path = tempFiles().paths[extension];
  if (path.empty()) {
    const char* dir = std::getenv("TMPDIR");
    path = std::string(dir && *dir ? dir : "/tmp") + "/aam25d-fuzz-" + std::to_string(getpid()) +
           "-input" + extension;
  }
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    std::perror(path.c_str());
    std::abort();  // the harness itself is broken: stop loudly rather than fuzz nothing
  }
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

uint8_t Bytes::u8() {
  if (size_ == 0) return 0;
  const uint8_t v = *data_;
  ++data_;
  --size_;
  return v;
}

uint16_t Bytes::u16() { return static_cast<uint16_t>(u8() | (u8() << 8)); }

double Bytes::f64() {
  uint8_t raw[8] = {};
  for (uint8_t& b : raw) b = u8();
  double v;
  std::memcpy(&v, raw, sizeof v);
  return v;
}

}  // namespace aam25d::fuzz
