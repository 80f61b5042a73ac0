#include "common/created_folders.h"

namespace aam25d {
namespace fs = std::filesystem;

CreatedFolders::CreatedFolders(const std::string& dir) {
  std::error_code ec;
  for (fs::path p = fs::absolute(dir, ec); !ec && !p.empty() && !fs::exists(p, ec);
       p = p.parent_path()) {
    created_.push_back(p);
    if (p == p.parent_path()) break;
  }
}

CreatedFolders::~CreatedFolders() {
  if (kept_) return;
  std::error_code ec;
  for (const fs::path& p : created_)
    if (fs::is_directory(p, ec) && fs::is_empty(p, ec)) fs::remove(p, ec);
}

}  // namespace aam25d
