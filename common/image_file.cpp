#include "common/image_file.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/error.h"

namespace aam25d {

namespace {

int imreadFlags(ImageMode mode) {
  switch (mode) {
    case ImageMode::kColour:
      return cv::IMREAD_COLOR;
    case ImageMode::kGrey:
      return cv::IMREAD_GRAYSCALE;
    case ImageMode::kGreyHalf:
      return cv::IMREAD_REDUCED_GRAYSCALE_2;
    case ImageMode::kGreyQuarter:
      return cv::IMREAD_REDUCED_GRAYSCALE_4;
  }
  return cv::IMREAD_COLOR;
}

}  // namespace

cv::Mat readImageFile(const std::string& path, ImageMode mode) {
  cv::Mat image;
  try {
    image = cv::imread(path, imreadFlags(mode));
  } catch (const cv::Exception&) {
    // OpenCV throws for some corrupt files and returns an empty image for others: one message.
  }
  if (image.empty())
    throw Error(path,
                "cannot read the image (missing, corrupt, truncated or an unsupported format)");
  return image;
}

}  // namespace aam25d
