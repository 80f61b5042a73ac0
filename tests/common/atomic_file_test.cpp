#include "common/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(AtomicFile, FailedWriteKeepsThePreviousContent) {
  const std::string dir = test::makeScratchDir("atomic");
  const std::string path = dir + "/out.txt";
  writeFileAtomically(path, [](std::ostream& o) { o << "first"; });
  EXPECT_THROW(writeFileAtomically(path,
                                   [](std::ostream& o) {
                                     o << "partial";
                                     throw Error("simulated failure");
                                   }),
               Error);
  EXPECT_EQ(slurp(path), "first");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(AtomicFile, MissingFolderIsNamed) {
  try {
    writeFileAtomically("/nonexistent-aam25d/x.txt", [](std::ostream& o) { o << "x"; });
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-aam25d/x.txt"), std::string::npos);
  }
}

}  // namespace
}  // namespace aam25d
