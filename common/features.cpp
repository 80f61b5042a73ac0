#include "common/features.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/error.h"

namespace aam25d {
namespace {

constexpr int kDsiftBins = 8;

// Gradient magnitude below which a pixel counts as flat (grey levels per pixel): far below
// what 8-bit quantisation and sensor noise give, so only truly constant regions are zero.
constexpr float kFlatGradient = 1e-3f;

void gradients(const cv::Mat& grey, cv::Mat* gx, cv::Mat* gy) {
  cv::Sobel(grey, *gx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0, cv::BORDER_REPLICATE);
  cv::Sobel(grey, *gy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0, cv::BORDER_REPLICATE);
}

cv::Mat igo(const cv::Mat& grey) {
  // Orientations of a derivative-of-Gaussian gradient: the raw 3x3 gradient's orientation is
  // noise wherever the image is nearly flat, and so is the feature image's own gradient, which
  // SFA and NFA step along (SFA converged from 2 of 30 perturbed starts on the fixture's
  // renders without the smoothing).
  cv::Mat smooth;
  cv::GaussianBlur(grey, smooth, cv::Size(), kIgoSigma, kIgoSigma, cv::BORDER_REPLICATE);
  cv::Mat gx, gy;
  gradients(smooth, &gx, &gy);
  cv::Mat out(grey.size(), CV_32FC2);
  cv::parallel_for_(cv::Range(0, grey.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const float* px = gx.ptr<float>(y);
      const float* py = gy.ptr<float>(y);
      cv::Vec2f* o = out.ptr<cv::Vec2f>(y);
      for (int x = 0; x < grey.cols; ++x) {
        const float m = std::hypot(px[x], py[x]);
        o[x] = m > kFlatGradient ? cv::Vec2f(px[x] / m, py[x] / m) : cv::Vec2f(0.f, 0.f);
      }
    }
  });
  return out;
}

cv::Mat dsift(const cv::Mat& grey) {
  cv::Mat gx, gy;
  gradients(grey, &gx, &gy);
  std::vector<cv::Mat> bins(kDsiftBins);
  for (cv::Mat& b : bins) b = cv::Mat::zeros(grey.size(), CV_32F);
  const float bin_width = static_cast<float>(2 * M_PI / kDsiftBins);
  // Rows (and then the bins) are independent: both cores where OpenCV has them.
  cv::parallel_for_(cv::Range(0, grey.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const float* px = gx.ptr<float>(y);
      const float* py = gy.ptr<float>(y);
      for (int x = 0; x < grey.cols; ++x) {
        const float m = std::hypot(px[x], py[x]);
        if (!(m > kFlatGradient)) continue;
        // Bin centres at k * bin_width; linear soft assignment between the two nearest.
        float a = std::atan2(py[x], px[x]) / bin_width;
        if (a < 0) a += kDsiftBins;
        const int k0 = static_cast<int>(a) % kDsiftBins;
        const float f = a - std::floor(a);
        bins[k0].ptr<float>(y)[x] += (1 - f) * m;
        bins[(k0 + 1) % kDsiftBins].ptr<float>(y)[x] += f * m;
      }
    }
  });
  cv::parallel_for_(cv::Range(0, kDsiftBins), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k)
      cv::GaussianBlur(bins[k], bins[k], cv::Size(), kDsiftCellSigma, kDsiftCellSigma,
                       cv::BORDER_REPLICATE);
  });
  cv::Mat out;
  cv::merge(bins, out);
  // L2 normalisation across the bins; the floor keeps flat regions near zero instead of
  // amplifying their noise to unit length.
  constexpr float kNormFloor = 1.0f;  // grey levels per pixel of pooled gradient
  cv::parallel_for_(cv::Range(0, out.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      float* o = out.ptr<float>(y);
      for (int x = 0; x < out.cols; ++x) {
        float* v = o + x * kDsiftBins;
        float s = 0;
        for (int k = 0; k < kDsiftBins; ++k) s += v[k] * v[k];
        const float inv = 1.f / std::sqrt(s + kNormFloor * kNormFloor);
        for (int k = 0; k < kDsiftBins; ++k) v[k] *= inv;
      }
    }
  });
  return out;
}

// Every feature type's name and channel count, in one place: the lookups, the parser and the
// list in messages all read it.
struct FeatureInfo {
  FeatureType type;
  const char* name;
  int channels;
};
constexpr FeatureInfo kFeatureTable[] = {{FeatureType::kGrey, "grey", 1},
                                         {FeatureType::kIgo, "igo", 2},
                                         {FeatureType::kDsift, "dsift", kDsiftBins}};

const FeatureInfo& infoOf(FeatureType type) {
  for (const FeatureInfo& f : kFeatureTable)
    if (f.type == type) return f;
  throw Error("unknown feature type");
}

}  // namespace

int featureChannels(FeatureType type) { return infoOf(type).channels; }

std::string featureName(FeatureType type) { return infoOf(type).name; }

std::optional<FeatureType> featureTypeNamed(const std::string& name) {
  for (const FeatureInfo& f : kFeatureTable)
    if (name == f.name) return f.type;
  return std::nullopt;
}

std::string featureNames() {
  std::string names;
  for (const FeatureInfo& f : kFeatureTable)
    names += (names.empty() ? "" : ", ") + std::string(f.name);
  return names;
}

cv::Mat featureImage(const cv::Mat& grey, FeatureType type) {
  if (grey.type() != CV_32FC1) throw Error("featureImage needs a CV_32F grey image");
  switch (type) {
    case FeatureType::kGrey:
      return grey;
    case FeatureType::kIgo:
      return igo(grey);
    case FeatureType::kDsift:
      return dsift(grey);
  }
  throw Error("featureImage: unknown feature type");
}

}  // namespace aam25d
