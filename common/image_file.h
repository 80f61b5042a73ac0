#pragma once
// The one image loader of the tools, the builder and the Python module, with one error rule: an
// image that cannot be read is an Error naming the file. A caller that may meet unreadable
// images on purpose (a folder scan that skips them) catches that Error and says so.
#include <opencv2/core/mat.hpp>
#include <string>

namespace aam25d {

enum class ImageMode {
  kColour,       // 8-bit BGR, as aam25d-fit hands images to the detectors and the fitter
  kGrey,         // 8-bit grey, as the builder warps training textures
  kGreyHalf,     // grey at half the size (a quick look for a box or a plausibility check)
  kGreyQuarter,  // grey at a quarter of the size
};

// Throws Error naming `path` when the file is missing, unreadable, corrupt or of a format
// OpenCV does not read.
cv::Mat readImageFile(const std::string& path, ImageMode mode = ImageMode::kColour);

}  // namespace aam25d
