#pragma once
// Undoes the creation of an output folder when a tool fails before writing into it, so that a
// failed run leaves nothing behind, not even an empty folder.

#include <filesystem>
#include <string>
#include <vector>

namespace aam25d {

class CreatedFolders {
 public:
  // Notes which of `dir` and its parents do not exist yet; construct it before creating `dir`.
  explicit CreatedFolders(const std::string& dir);
  // Removes those folders again, innermost first and only while empty, unless keep() was called.
  ~CreatedFolders();
  CreatedFolders(const CreatedFolders&) = delete;
  CreatedFolders& operator=(const CreatedFolders&) = delete;
  void keep() { kept_ = true; }

 private:
  std::vector<std::filesystem::path> created_;
  bool kept_ = false;
};

}  // namespace aam25d
