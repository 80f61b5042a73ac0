#pragma once
// aam25d-build's whole run, for its main (build_main.cpp) and for front ends that run the same
// build with its heavy passes elsewhere (python/aam25d_dask_build.py: on a Dask cluster).
#include "builder/prior_selection.h"
#include "builder/training_textures.h"

namespace aam25d {

// Where a build's parallel work runs; an empty member: in this process.
struct BuildExecution {
  WarpedTextureBlocksFactory texture_blocks;  // every level's texture warping and PCA passes
  HeldOutFitsFactory held_out_fits;           // the prior weight's held-out fits
};

// Runs aam25d-build with these arguments (argv[0] the program's name); returns its exit status.
// Throws UsageError for bad arguments and Error for bad input, as runTool maps them.
int runBuild(int argc, char** argv, const BuildExecution& execution = {});

// aam25d-build's usage text (--help).
const char* buildUsage();

}  // namespace aam25d
