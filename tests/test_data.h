#pragma once
// Where tests find data: the real files (AAM25D_DATA, default ../shared/data beside the
// repository), the repository's own data/ folder, the built tools, and a fresh scratch folder.
#include <string>

namespace aam25d::test {

std::string sharedDataDir();                     // real data; tests skip when it is absent
std::string sharedData(const std::string& rel);  // sharedDataDir() + "/" + rel
bool haveSharedData();
std::string repoData(const std::string& rel);        // files carried by the repository
std::string toolPath(const std::string& name);       // built command-line tool
std::string makeScratchDir(const std::string& tag);  // empty temporary folder, unique per call
int runCommand(const std::string& command,
               std::string* output = nullptr);  // exit code + stdout/err

}  // namespace aam25d::test
