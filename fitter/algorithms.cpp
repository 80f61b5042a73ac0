#include "fitter/algorithms.h"

#include <iterator>

#include "common/error.h"
#include "common/text_case.h"

namespace aam25d {
namespace {

// The rows follow the Algorithm enum; algorithmInfo() checks it. Constant-initialised, so the
// table is complete before any other file's static initialisers read it.
constexpr AlgorithmInfo kTable[] = {
    {Algorithm::kSfa, "sfa", AlgorithmFamily::kForwardsAdditive25d,
     AppearanceHandling::kSimultaneous, GradientSource::kImage, Weighting::kUniform,
     "Simultaneous Forwards Additive"},
    {Algorithm::kNfa, "nfa", AlgorithmFamily::kForwardsAdditive25d, AppearanceHandling::kNormalised,
     GradientSource::kImage, Weighting::kUniform, "Normalization Forwards Additive"},
    {Algorithm::kEsfa, "esfa", AlgorithmFamily::kForwardsAdditive25d,
     AppearanceHandling::kSimultaneous, GradientSource::kAppearance, Weighting::kUniform,
     "Efficient Simultaneous Forwards Additive"},
    {Algorithm::kEnfa, "enfa", AlgorithmFamily::kForwardsAdditive25d,
     AppearanceHandling::kNormalised, GradientSource::kAppearance, Weighting::kUniform,
     "Efficient Normalization Forwards Additive"},
    {Algorithm::kRsfa, "rsfa", AlgorithmFamily::kForwardsAdditive25d,
     AppearanceHandling::kSimultaneous, GradientSource::kImage, Weighting::kRobust,
     "Robust Simultaneous Forwards Additive"},
    {Algorithm::kRnfa, "rnfa", AlgorithmFamily::kForwardsAdditive25d,
     AppearanceHandling::kNormalised, GradientSource::kImage, Weighting::kRobust,
     "Robust Normalization Forwards Additive"},
    {Algorithm::kErsfa, "ersfa", AlgorithmFamily::kForwardsAdditive25d,
     AppearanceHandling::kSimultaneous, GradientSource::kAppearance, Weighting::kRobust,
     "Efficient Robust Simultaneous Forwards Additive"},
    {Algorithm::kErnfa, "ernfa", AlgorithmFamily::kForwardsAdditive25d,
     AppearanceHandling::kNormalised, GradientSource::kAppearance, Weighting::kRobust,
     "Efficient Robust Normalization Forwards Additive"},
    {Algorithm::kPo2d, "po2d", AlgorithmFamily::kInverseCompositional2d,
     AppearanceHandling::kNormalised, GradientSource::kAppearance, Weighting::kUniform,
     "Project-Out inverse compositional 2D AAM"},
    {Algorithm::kSic2d, "sic2d", AlgorithmFamily::kInverseCompositional2d,
     AppearanceHandling::kSimultaneous, GradientSource::kAppearance, Weighting::kUniform,
     "Simultaneous Inverse Compositional 2D AAM"},
    {Algorithm::kPo2d3d, "po2d3d", AlgorithmFamily::kInverseCompositional2d,
     AppearanceHandling::kNormalised, GradientSource::kAppearance, Weighting::kUniform,
     "Project-Out combined 2D+3D AAM", true},
    {Algorithm::kSic2d3d, "sic2d3d", AlgorithmFamily::kInverseCompositional2d,
     AppearanceHandling::kSimultaneous, GradientSource::kAppearance, Weighting::kUniform,
     "Simultaneous Inverse Compositional combined 2D+3D AAM", true},
};

}  // namespace

const std::vector<AlgorithmInfo>& algorithmTable() {
  static const std::vector<AlgorithmInfo> table(std::begin(kTable), std::end(kTable));
  return table;
}

const AlgorithmInfo& algorithmInfo(Algorithm a) {
  const size_t i = static_cast<size_t>(a);
  if (i >= std::size(kTable) || kTable[i].id != a) throw Error("algorithm table out of order");
  return kTable[i];
}

Algorithm algorithmFromName(const std::string& name) {
  const std::string lower = lowerCase(name);
  for (const AlgorithmInfo& row : kTable)
    if (lower == row.name) return row.id;
  throw Error("unknown algorithm '" + name + "' (expected " +
              algorithmNames(AlgorithmFamily::kForwardsAdditive25d) + ", or for 2D models " +
              algorithmNames(AlgorithmFamily::kInverseCompositional2d) + ")");
}

std::string algorithmName(Algorithm a) { return algorithmInfo(a).name; }

std::string algorithmNames(const std::function<bool(const AlgorithmInfo&)>& which) {
  std::string out;
  for (const AlgorithmInfo& row : kTable)
    if (which(row)) out += (out.empty() ? "" : ", ") + std::string(row.name);
  return out;
}
std::string algorithmNames(AlgorithmFamily family) {
  return algorithmNames([family](const AlgorithmInfo& row) { return row.family == family; });
}

bool isSimultaneous(Algorithm a) {
  return algorithmInfo(a).appearance == AppearanceHandling::kSimultaneous;
}
bool isEfficient(Algorithm a) {
  const AlgorithmInfo& row = algorithmInfo(a);
  return row.family == AlgorithmFamily::kForwardsAdditive25d &&
         row.gradient == GradientSource::kAppearance;
}
bool isRobust(Algorithm a) { return algorithmInfo(a).weighting == Weighting::kRobust; }
bool is2dAlgorithm(Algorithm a) {
  return algorithmInfo(a).family == AlgorithmFamily::kInverseCompositional2d;
}
bool uses3dConstraint(Algorithm a) { return algorithmInfo(a).shape3d_constraint; }

PixelNoise pixelNoiseFromName(const std::string& name) {
  if (name == "uniform") return PixelNoise::kUniform;
  if (name == "per-sample") return PixelNoise::kPerSample;
  throw Error("unknown pixel noise model '" + name + "' (uniform, per-sample)");
}

std::string pixelNoiseName(PixelNoise noise) {
  return noise == PixelNoise::kUniform ? "uniform" : "per-sample";
}

}  // namespace aam25d
