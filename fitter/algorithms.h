#pragma once
// The one table of fitting algorithms: each row names an algorithm and the policies its
// iteration is built from (fitter/internal/fit_driver.h runs them). Adding an algorithm is one row here
// plus, where no existing policy fits, one policy class.
#include <functional>
#include <string>
#include <vector>

#include "fitter/types.h"

namespace aam25d {

// Which model the algorithm fits and how its warp is updated.
enum class AlgorithmFamily {
  kForwardsAdditive25d,     // 2.5D models: p, q += increment (section 3)
  kInverseCompositional2d,  // 2D models: W(x; r) o W(x; dr)^-1 (the paper's baselines)
};
// How the appearance parameters lambda are treated.
enum class AppearanceHandling {
  kSimultaneous,  // solved with shape and pose in one system (SFA, eqs. 14-19; SIC 2D)
  kNormalised,    // projected out of the error each iteration (NFA, eqs. 23-27; RNFA, 38-40; PO 2D)
};
// Which gradient the steepest-descent images use (2.5D; the 2D baselines always use the
// template's).
enum class GradientSource {
  kImage,       // the input image's gradient, warped (the exact algorithms, eq. 21)
  kAppearance,  // the model appearance's gradient (the efficient algorithms, eqs. 28-30)
};
enum class Weighting {
  kUniform,  // least squares
  kRobust,   // Talwar weights and visibility (section 3.4, eq. 32)
};

struct AlgorithmInfo {
  Algorithm id;
  const char* name;  // lower case, as the command line spells it
  AlgorithmFamily family;
  AppearanceHandling appearance;
  GradientSource gradient;
  Weighting weighting;
  const char* title;  // what the paper (or the baseline's authors) call it
  // The combined 2D+3D AAM: the 2D shape constrained to project a 3D instance (2D models with
  // Model::shape3d).
  bool shape3d_constraint = false;
};

// Every algorithm, in the order of the Algorithm enum.
const std::vector<AlgorithmInfo>& algorithmTable();
const AlgorithmInfo& algorithmInfo(Algorithm a);

// "esfa" -> kEsfa, "po2d" -> kPo2d etc. (case-insensitive); throws Error naming the known ones.
Algorithm algorithmFromName(const std::string& name);
std::string algorithmName(Algorithm a);
// The names of the rows `which` accepts, comma separated ("sfa, nfa, ..."), for messages and
// usage texts; the second form, those of one family.
std::string algorithmNames(const std::function<bool(const AlgorithmInfo&)>& which);
std::string algorithmNames(AlgorithmFamily family);

// "uniform", "per-sample" (the command line's and the Python module's names); throws Error on
// another name.
PixelNoise pixelNoiseFromName(const std::string& name);
std::string pixelNoiseName(PixelNoise noise);

bool isSimultaneous(Algorithm a);    // solves lambda with p, q (SFA family, SIC 2D)
bool isEfficient(Algorithm a);       // 2.5D: gradients of the appearance, not of the image
bool isRobust(Algorithm a);          // Talwar weights + back-face culling
bool is2dAlgorithm(Algorithm a);     // PO 2D, SIC 2D and their 2D+3D forms: fit 2D models only
bool uses3dConstraint(Algorithm a);  // PO 2D+3D, SIC 2D+3D: need Model::shape3d

}  // namespace aam25d
