#include "common/record_file.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "common/crc32.h"
#include "common/error.h"

namespace aam25d {

namespace {

constexpr size_t kHeaderBytes = 32;
constexpr size_t kMaxNameBytes = 256;
constexpr size_t kMaxDims = 4;
constexpr uint32_t kMaxRecords = 100000;

static_assert(sizeof(double) == 8 && sizeof(float) == 4, "IEEE 754 sizes expected");

template <typename T>
void put(std::vector<uint8_t>& out, T value) {
  // The format is little-endian; every supported host (x86-64, arm64) is too.
  const auto* p = reinterpret_cast<const uint8_t*>(&value);
  out.insert(out.end(), p, p + sizeof(T));
}

class Cursor {
 public:
  Cursor(const std::vector<uint8_t>& data, size_t begin, size_t end, const std::string& source)
      : data_(data), pos_(begin), end_(end), source_(source) {}

  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    T value;
    std::memcpy(&value, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  void need(uint64_t bytes, const std::string& what) const {
    if (bytes > end_ - pos_)
      throw Error(source_, "truncated: " + what + " needs " + std::to_string(bytes) +
                               " bytes but only " + std::to_string(end_ - pos_) + " remain");
  }
  const uint8_t* take(uint64_t bytes, const std::string& what) {
    need(bytes, what);
    const uint8_t* p = data_.data() + pos_;
    pos_ += bytes;
    return p;
  }
  size_t remaining() const { return end_ - pos_; }

 private:
  const std::vector<uint8_t>& data_;
  size_t pos_, end_;
  const std::string& source_;
};

bool validName(const std::string& name) {
  if (name.empty()) return false;
  for (char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '.')) return false;
  return true;
}

}  // namespace

size_t recordTypeSize(RecordType type) {
  switch (type) {
    case RecordType::kFloat64:
      return 8;
    case RecordType::kFloat32:
      return 4;
    case RecordType::kInt32:
      return 4;
    case RecordType::kUInt8:
      return 1;
    case RecordType::kText:
      return 1;
  }
  return 0;
}

uint64_t Record::elementCount() const {
  uint64_t n = 1;
  for (uint64_t d : dims) n *= d;
  return n;
}

std::vector<uint8_t> encodeRecordFile(const RecordFile& file) {
  if (file.magic.size() != 8) throw Error("record file magic must be 8 bytes");
  std::vector<uint8_t> payload;
  for (const std::string& name : file.order) {
    const Record& r = file.records.at(name);
    if (!validName(name) || name.size() > kMaxNameBytes) throw Error("invalid record name " + name);
    if (r.dims.size() > kMaxDims) throw Error("record " + name + " has too many dimensions");
    if (r.bytes.size() != r.elementCount() * recordTypeSize(r.type))
      throw Error("record " + name + " data size does not match its shape");
    put<uint16_t>(payload, static_cast<uint16_t>(name.size()));
    payload.insert(payload.end(), name.begin(), name.end());
    put<uint8_t>(payload, static_cast<uint8_t>(r.type));
    put<uint8_t>(payload, static_cast<uint8_t>(r.dims.size()));
    for (uint64_t d : r.dims) put<uint64_t>(payload, d);
    payload.insert(payload.end(), r.bytes.begin(), r.bytes.end());
  }
  std::vector<uint8_t> out;
  out.reserve(kHeaderBytes + payload.size());
  out.insert(out.end(), file.magic.begin(), file.magic.end());
  put<uint16_t>(out, file.major);
  put<uint16_t>(out, file.minor);
  put<uint32_t>(out, static_cast<uint32_t>(file.order.size()));
  put<uint64_t>(out, payload.size());
  put<uint32_t>(out, crc32(payload.data(), payload.size()));
  put<uint32_t>(out, 0);
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

RecordFile decodeRecordFile(const std::vector<uint8_t>& data, const std::string& source,
                            const std::string& expected_magic) {
  // The magic first, so that a file of another kind is named as such rather than as truncated.
  RecordFile file;
  if (data.size() >= 8) {
    file.magic.assign(reinterpret_cast<const char*>(data.data()), 8);
    if (file.magic != expected_magic) throw Error(source, "not an aam25d model file (wrong magic)");
  }
  if (data.size() < kHeaderBytes)
    throw Error(source, "truncated: " + std::to_string(data.size()) +
                            " bytes is shorter than the 32-byte header");
  Cursor header(data, 8, kHeaderBytes, source);
  file.major = header.get<uint16_t>("major version");
  file.minor = header.get<uint16_t>("minor version");
  const uint32_t count = header.get<uint32_t>("record count");
  const uint64_t payload_bytes = header.get<uint64_t>("payload size");
  const uint32_t checksum = header.get<uint32_t>("checksum");
  if (payload_bytes != data.size() - kHeaderBytes)
    throw Error(source,
                (payload_bytes > data.size() - kHeaderBytes ? "truncated" : "trailing data") +
                    std::string(": header announces ") + std::to_string(payload_bytes) +
                    " payload bytes, file holds " + std::to_string(data.size() - kHeaderBytes));
  if (count > kMaxRecords) throw Error(source, "implausible record count " + std::to_string(count));
  if (crc32(data.data() + kHeaderBytes, payload_bytes) != checksum)
    throw Error(source, "checksum mismatch: the file is corrupt");

  Cursor cur(data, kHeaderBytes, data.size(), source);
  for (uint32_t i = 0; i < count; ++i) {
    const std::string where = "record " + std::to_string(i + 1);
    const uint16_t name_len = cur.get<uint16_t>((where + " name length").c_str());
    if (name_len == 0 || name_len > kMaxNameBytes)
      throw Error(source, where + " has an invalid name length " + std::to_string(name_len));
    const uint8_t* name_bytes = cur.take(name_len, where + " name");
    std::string name(reinterpret_cast<const char*>(name_bytes), name_len);
    if (!validName(name)) throw Error(source, where + " has an invalid name");
    if (file.records.count(name)) throw Error(source, "duplicate record '" + name + "'");
    Record r;
    const uint8_t type = cur.get<uint8_t>("record type");
    if (type < 1 || type > 5)
      throw Error(source, "record '" + name + "' has unknown type " + std::to_string(type));
    r.type = static_cast<RecordType>(type);
    const uint8_t ndim = cur.get<uint8_t>("record rank");
    if (ndim > kMaxDims)
      throw Error(source, "record '" + name + "' has " + std::to_string(ndim) + " dimensions");
    // Bound the element count by the bytes left before multiplying, so no overflow and no
    // allocation beyond what the file really holds.
    const uint64_t item = recordTypeSize(r.type);
    uint64_t elements = 1;
    for (uint8_t d = 0; d < ndim; ++d) {
      const uint64_t dim = cur.get<uint64_t>("record dimension");
      if (dim != 0 && elements > cur.remaining() / item / dim + 1)
        throw Error(source, "record '" + name + "' is larger than the file");
      elements *= dim;
      r.dims.push_back(dim);
    }
    if (elements > cur.remaining() / item)
      throw Error(source, "truncated: record '" + name + "' is larger than the bytes left");
    const uint64_t bytes = elements * item;
    const uint8_t* p = cur.take(bytes, "record '" + name + "' data");
    r.bytes.assign(p, p + bytes);
    file.order.push_back(name);
    file.records.emplace(name, std::move(r));
  }
  if (cur.remaining() != 0) throw Error(source, "unexpected bytes after the last record");
  return file;
}

uint32_t recordFileChecksum(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> header(kHeaderBytes);
  if (!in.read(reinterpret_cast<char*>(header.data()), kHeaderBytes))
    throw Error(path, "cannot read the 32-byte header");
  return Cursor(header, 24, 28, path).get<uint32_t>("checksum");
}

std::vector<uint8_t> readFileBytes(const std::string& path, uint64_t max_bytes) {
  std::error_code ec;  // a folder opens as a stream of "implausible" size: say what it is
  if (std::filesystem::is_directory(path, ec)) throw Error(path, "is a folder, not a file");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error(path, "cannot open file (missing or unreadable)");
  const std::streamoff size = in.tellg();
  if (size < 0) throw Error(path, "cannot determine the file size");
  if (static_cast<uint64_t>(size) > max_bytes) throw Error(path, "file is implausibly large");
  std::vector<uint8_t> data(static_cast<size_t>(size));
  in.seekg(0);
  if (size > 0 && !in.read(reinterpret_cast<char*>(data.data()), size))
    throw Error(path, "read failed");
  return data;
}

}  // namespace aam25d
