#pragma once
// The container of the model file: a fixed header followed by named, typed n-d arrays
// ("records"), with a CRC-32 over the payload. docs/model-format.md describes every byte.
// The container knows nothing about models; common/model_file.* maps a Model onto records.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace aam25d {

enum class RecordType : uint8_t { kFloat64 = 1, kFloat32 = 2, kInt32 = 3, kUInt8 = 4, kText = 5 };

struct Record {
  RecordType type = RecordType::kFloat64;
  std::vector<uint64_t> dims;  // row-major (C order); empty = scalar
  std::vector<uint8_t> bytes;  // little-endian element data

  uint64_t elementCount() const;
};

struct RecordFile {
  std::string magic;  // 8 bytes
  uint16_t major = 0;
  uint16_t minor = 0;
  std::vector<std::string> order;  // record names in file order
  std::map<std::string, Record> records;
};

size_t recordTypeSize(RecordType type);

// Serialises the whole file into memory (header + payload).
std::vector<uint8_t> encodeRecordFile(const RecordFile& file);

// Parses a file image. Every size is checked against the bytes actually present before anything
// is allocated; problems throw aam25d::Error naming `source`.
RecordFile decodeRecordFile(const std::vector<uint8_t>& data, const std::string& source,
                            const std::string& expected_magic);

// The payload checksum that a file's header records, read from its first 32 bytes (the payload
// itself is not checked): a cheap identity of a file already loaded, e.g. the model a video's
// partial run was tracked with. Throws Error naming the path when the header is missing.
uint32_t recordFileChecksum(const std::string& path);

// Reads a whole file with a size bound (default 4 GiB), naming the path on failure.
std::vector<uint8_t> readFileBytes(const std::string& path, uint64_t max_bytes = 4ull << 30);

}  // namespace aam25d
