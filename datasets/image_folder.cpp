#include "datasets/image_folder.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <set>

#include "common/error.h"
#include "common/text_case.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

bool isDigit(char c) { return c >= '0' && c <= '9'; }

bool isImageName(const std::string& name) {
  static const std::set<std::string> exts = {".jpg", ".jpeg", ".png", ".bmp",
                                             ".tif", ".tiff", ".ppm", ".pgm"};
  return exts.count(lowerCase(fs::path(name).extension().string())) > 0;
}

// Digit runs compare by value (leading zeros ignored), everything else bytewise, so UTF-8 names
// keep a stable order; ties fall back to the plain string so the order is total.
int naturalCompare(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (isDigit(a[i]) && isDigit(b[j])) {
      size_t ie = i, je = j;
      while (ie < a.size() && isDigit(a[ie])) ++ie;
      while (je < b.size() && isDigit(b[je])) ++je;
      size_t iz = i, jz = j;
      while (iz + 1 < ie && a[iz] == '0') ++iz;
      while (jz + 1 < je && b[jz] == '0') ++jz;
      if (ie - iz != je - jz) return ie - iz < je - jz ? -1 : 1;
      int c = a.compare(iz, ie - iz, b, jz, je - jz);
      if (c != 0) return c < 0 ? -1 : 1;
      i = ie;
      j = je;
      continue;
    }
    if (a[i] != b[j]) {
      return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]) ? -1 : 1;
    }
    ++i;
    ++j;
  }
  if (i < a.size() || j < b.size()) return i < a.size() ? 1 : -1;
  return a.compare(b) < 0 ? -1 : (a == b ? 0 : 1);
}

bool naturalLess(const std::string& a, const std::string& b) { return naturalCompare(a, b) < 0; }

std::string fileName(const std::string& path) { return fs::path(path).filename().string(); }

// First few names of a list, for messages that stay readable with hundreds of frames.
std::string firstFew(const std::vector<std::string>& names, size_t limit = 5) {
  std::string out;
  for (size_t i = 0; i < names.size() && i < limit; ++i) {
    out += (i ? ", " : "") + std::string("'") + names[i] + "'";
  }
  if (names.size() > limit) out += " and " + std::to_string(names.size() - limit) + " more";
  return out;
}

}  // namespace

std::vector<std::string> listImages(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw Error(dir, "image folder not found");
  if (!fs::is_directory(dir, ec)) throw Error(dir, "is a file, not an image folder");
  std::vector<std::string> names;
  fs::directory_iterator it(dir, ec);
  if (ec) throw Error(dir, "cannot list the folder: " + ec.message());
  for (const fs::directory_entry& entry : it) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name[0] == '.') continue;  // hidden files, e.g. macOS "._x.jpg"
    std::error_code fec;
    if (!entry.is_regular_file(fec) || !isImageName(name)) continue;
    names.push_back(name);
  }
  if (names.empty()) {
    throw Error(dir, "holds no images (.jpg .jpeg .png .bmp .tif .tiff .ppm .pgm)");
  }
  std::sort(names.begin(), names.end(), naturalLess);
  std::vector<std::string> paths;
  paths.reserve(names.size());
  for (const std::string& n : names) paths.push_back((fs::path(dir) / n).string());
  return paths;
}

std::string frameKey(const std::string& path) {
  const std::string stem = fs::path(path).stem().string();
  size_t begin = stem.size();
  while (begin > 0 && isDigit(stem[begin - 1])) --begin;
  if (begin == stem.size()) return stem;
  size_t first = stem.find_first_not_of('0', begin);
  return first == std::string::npos ? "0" : stem.substr(first);
}

std::vector<FrameGroup> pairFrames(const std::vector<std::string>& dirs, bool allow_partial,
                                   std::vector<std::string>* warnings) {
  if (dirs.empty()) throw Error("pairFrames: no image folders given");
  const size_t n = dirs.size();
  // Per folder: key -> image path.
  std::vector<std::map<std::string, std::string>> by_key(n);
  std::set<std::string> all_keys;
  for (size_t d = 0; d < n; ++d) {
    for (const std::string& image : listImages(dirs[d])) {
      const std::string key = frameKey(image);
      auto [it, inserted] = by_key[d].emplace(key, image);
      if (!inserted) {
        throw Error(dirs[d], "'" + fileName(it->second) + "' and '" + fileName(image) +
                                 "' both have frame number '" + key +
                                 "'; frames could not be paired across cameras");
      }
      all_keys.insert(key);
    }
  }

  auto presentIn = [&](const std::string& key) {
    size_t count = 0;
    for (size_t d = 0; d < n; ++d) count += by_key[d].count(key);
    return count;
  };

  if (!allow_partial) {
    // Name the first folder with unmatched files, and list the others' too.
    std::string first_dir;
    std::string problem;
    for (size_t d = 0; d < n; ++d) {
      std::vector<std::string> unmatched;
      for (const auto& [key, image] : by_key[d]) {
        if (presentIn(key) != n) unmatched.push_back(fileName(image));
      }
      std::sort(unmatched.begin(), unmatched.end(), naturalLess);
      if (unmatched.empty()) continue;
      if (first_dir.empty()) {
        first_dir = dirs[d];
        problem = std::to_string(unmatched.size()) + " image(s) without the same frame number in " +
                  "every other folder: " + firstFew(unmatched);
      } else {
        problem += "; '" + dirs[d] + "' has " + firstFew(unmatched);
      }
    }
    if (!first_dir.empty()) {
      throw Error(first_dir, problem +
                                 " (the camera folders hold different frame sets; allow "
                                 "partial pairing to keep only matched frames)");
    }
  }

  const size_t needed = std::min<size_t>(2, n);
  std::vector<std::string> keys(all_keys.begin(), all_keys.end());
  std::sort(keys.begin(), keys.end(), naturalLess);
  std::vector<FrameGroup> groups;
  for (const std::string& key : keys) {
    const size_t count = presentIn(key);
    if (count < needed) {
      for (size_t d = 0; d < n; ++d) {
        auto it = by_key[d].find(key);
        if (it != by_key[d].end() && warnings) {
          warnings->push_back("'" + it->second + "': no frame " + key +
                              " in any other folder; skipped");
        }
      }
      continue;
    }
    FrameGroup group;
    group.key = key;
    for (size_t d = 0; d < n; ++d) {
      auto it = by_key[d].find(key);
      if (it != by_key[d].end()) {
        group.images.push_back(it->second);
      } else {
        group.images.push_back("");
        if (warnings) {
          warnings->push_back("'" + dirs[d] + "': no frame " + key + "; kept with " +
                              std::to_string(count) + " of " + std::to_string(n) + " views");
        }
      }
    }
    groups.push_back(std::move(group));
  }
  return groups;
}

}  // namespace aam25d
