#pragma once
// Dense image features for the appearance model (Antonakos, Alabort-i-Medina, Tzimiropoulos,
// Zafeiriou, "Feature-Based Lucas-Kanade and Active Appearance Models", IEEE TIP 2015): the
// feature image is computed once per input image (and per coarse level, from that level's
// smoothed image), and the fit warps its channels, never extracting features from a warped
// image. The builder and the fitter compute it with this one function, so the two cannot
// disagree.
//
// A texture of C channels is laid out channel-major over the texture frame's N pixels: values
// [c N, (c + 1) N) are channel c (common/warp.h sampleBilinear).
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace aam25d {

enum class FeatureType {
  kGrey,  // the grey level, 0..255 (the paper's appearance); 1 channel
  // Image gradient orientations (Tzimiropoulos, Zafeiriou, Pantic, "Subspace learning from
  // image gradient orientations", TPAMI 2012): cos and sin of the angle of the gradient of the
  // image smoothed by a Gaussian of kIgoSigma pixels, 2 channels, invariant to the
  // illumination's gain and offset; 0 where the image is flat.
  kIgo,
  // Dense SIFT reduced to one spatial bin of 8 orientations, as menpofit's fast_dsift: per
  // pixel the gradient magnitude soft-assigned to 8 signed-orientation bins, pooled by a
  // Gaussian of kDsiftCellSigma pixels and L2-normalised across the 8 channels.
  kDsift,
};

inline constexpr double kIgoSigma = 1.0;        // pixels of the image the features come from
inline constexpr double kDsiftCellSigma = 2.0;  // pixels of the image the features come from

int featureChannels(FeatureType type);
std::string featureName(FeatureType type);  // "grey", "igo", "dsift"
// The type a name means (exact, lower case); nullopt for a name this build does not know.
std::optional<FeatureType> featureTypeNamed(const std::string& name);
std::string featureNames();  // "grey, igo, dsift": for messages and --help

// The feature image of a CV_32FC1 grey image (grey levels): CV_32FC(featureChannels(type)) of
// the same size. Grey returns `grey` itself (no copy). Gradients are central differences
// (Sobel, 3x3, scaled to grey levels per pixel) with replicated borders.
cv::Mat featureImage(const cv::Mat& grey, FeatureType type);

}  // namespace aam25d
