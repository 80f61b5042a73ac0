// aam25d-build: annotated stereo (multi-camera) captures -> metric 3D PDM -> model file.
#include "builder/tools/build_tool.h"
#include "common/cli.h"

int main(int argc, char** argv) {
  aam25d::exitOnVersionFlag("aam25d-build", argc, argv);
  return aam25d::runTool("aam25d-build", aam25d::buildUsage(),
                         [&] { return aam25d::runBuild(argc, argv); });
}
