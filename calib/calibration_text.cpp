#include "calib/calibration_text.h"

#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include "calib/opencv_text_check.h"
#include "common/error.h"

namespace aam25d {
namespace {

std::string tooLarge(const char* what) {
  return std::string(what) + " more than " + std::to_string(kMaxCalibrationTextBytes >> 20) +
         " MB: not a calibration file";
}

std::string gunzip(const std::string& path, const std::string& packed) {
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK) throw Error(path, "cannot start gzip decompression");
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(packed.data()));
  z.avail_in = static_cast<uInt>(packed.size());
  std::string text;
  char chunk[65536];
  int rc = Z_OK;
  while (true) {
    z.next_out = reinterpret_cast<Bytef*>(chunk);
    z.avail_out = sizeof chunk;
    rc = inflate(&z, Z_NO_FLUSH);
    text.append(chunk, sizeof chunk - z.avail_out);
    if (text.size() > kMaxCalibrationTextBytes) {
      inflateEnd(&z);
      throw Error(path, tooLarge("decompresses to"));
    }
    if (rc == Z_STREAM_END) {
      if (z.avail_in == 0) break;
      inflateReset(&z);  // gzip allows several members, one after the other
      continue;
    }
    if (rc == Z_BUF_ERROR && z.avail_in == 0) {
      inflateEnd(&z);
      throw Error(path, "truncated gzip data");
    }
    if (rc != Z_OK && rc != Z_BUF_ERROR) {
      inflateEnd(&z);
      throw Error(path, "corrupt gzip data (" + std::string(z.msg ? z.msg : "zlib error") + ")");
    }
  }
  inflateEnd(&z);
  return text;
}

}  // namespace

std::string readCalibrationText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, std::string("cannot read: ") + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0);
  if (size < 0) throw Error(path, "cannot read: not a regular file");
  if (static_cast<size_t>(size) > kMaxCalibrationTextBytes) throw Error(path, tooLarge("holds"));
  std::string bytes(static_cast<size_t>(size), '\0');
  if (!in.read(bytes.data(), size)) throw Error(path, "cannot read the whole file");
  const std::string text = isGzipPath(path) ? gunzip(path, bytes) : bytes;
  checkCalibrationText(path, text);
  return text;
}

bool isGzipPath(const std::string& path) {
  return path.size() >= 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
}

std::string gzipText(const std::string& text) {
  z_stream z{};
  if (deflateInit2(&z, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw Error("cannot start gzip compression");
  std::string out(deflateBound(&z, static_cast<uLong>(text.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
  z.avail_in = static_cast<uInt>(text.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&z, Z_FINISH);  // one call: the output holds deflateBound bytes
  out.resize(out.size() - z.avail_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw Error("gzip compression failed");
  return out;
}

}  // namespace aam25d
