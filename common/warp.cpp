#include "common/warp.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/contour_slide.h"
#include "common/error.h"
#include "common/pdm.h"

namespace aam25d {

std::vector<Eigen::Vector2d> projectedMesh(const Model& model, const Eigen::VectorXd& p,
                                           const RigidTransform& pose) {
  return projectPoints(model.camera, pose,
                       slidShape(model.contour_curves, shapeInstance(model.pdm, p), pose));
}

Eigen::Matrix2Xd warpPositions(const TextureFrame& frame,
                               const std::vector<Eigen::Vector2d>& image_vertices) {
  Eigen::Matrix2Xd out(2, frame.pixelCount());
  warpPositionsInto(frame, image_vertices, 0, frame.pixelCount(), &out);
  return out;
}

void warpPositionsInto(const TextureFrame& frame,
                       const std::vector<Eigen::Vector2d>& image_vertices, int begin, int end,
                       Eigen::Matrix2Xd* out) {
  if (image_vertices.size() != frame.vertices.size())
    throw Error("warp: " + std::to_string(image_vertices.size()) +
                " image vertices for a mesh of " + std::to_string(frame.vertices.size()));
  if (out->cols() != frame.pixelCount() || begin < 0 || end > frame.pixelCount())
    throw Error("warp: the positions do not match the frame");
  for (int i = begin; i < end; ++i) {
    const Eigen::Vector3i& t = frame.triangles[frame.pixel_triangle[i]];
    out->col(i) = frame.weights(0, i) * image_vertices[t[0]] +
                  frame.weights(1, i) * image_vertices[t[1]] +
                  frame.weights(2, i) * image_vertices[t[2]];
  }
}

cv::Mat toGreyFloat(const cv::Mat& image) {
  if (image.empty()) throw Error("warp: empty image");
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  else if (image.channels() == 1)
    grey = image;
  else
    throw Error("warp: images must have 1, 3 or 4 channels");
  cv::Mat out;
  grey.convertTo(out, CV_32F);
  return out;
}

Eigen::VectorXf sampleBilinear(const cv::Mat& image, const Eigen::Matrix2Xd& positions,
                               int* outside) {
  Eigen::VectorXf values(positions.cols() * image.channels());
  const int out = sampleBilinearInto(image, positions, 0, positions.cols(), &values);
  if (outside) *outside = out;
  return values;
}

int sampleBilinearInto(const cv::Mat& image, const Eigen::Matrix2Xd& positions, Eigen::Index begin,
                       Eigen::Index end, Eigen::VectorXf* values) {
  if (image.depth() != CV_32F) throw Error("sampleBilinear needs a CV_32F image");
  const int w = image.cols, h = image.rows, C = image.channels();
  const Eigen::Index n = positions.cols();
  if (values->size() != n * C || begin < 0 || end > n)
    throw Error("sampleBilinear: the values do not match the positions");
  float* v = values->data();
  int out = 0;
  for (Eigen::Index i = begin; i < end; ++i) {
    double x = positions(0, i), y = positions(1, i);
    if (!(x >= 0 && y >= 0 && x <= w - 1 && y <= h - 1)) {
      ++out;
      x = std::isfinite(x) ? std::clamp(x, 0.0, w - 1.0) : 0.0;
      y = std::isfinite(y) ? std::clamp(y, 0.0, h - 1.0) : 0.0;
    }
    const int x0 = std::min(static_cast<int>(x), w - 2 < 0 ? 0 : w - 2);
    const int y0 = std::min(static_cast<int>(y), h - 2 < 0 ? 0 : h - 2);
    const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    const float* r0 = image.ptr<float>(y0);
    const float* r1 = image.ptr<float>(y1);
    if (C == 1) {  // grey: the loop below for c = 0, without its index arithmetic
      v[i] = (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
      continue;
    }
    for (int c = 0; c < C; ++c)
      v[c * n + i] = (1 - fy) * ((1 - fx) * r0[x0 * C + c] + fx * r0[x1 * C + c]) +
                     fy * ((1 - fx) * r1[x0 * C + c] + fx * r1[x1 * C + c]);
  }
  return out;
}

Eigen::VectorXf warpToFrame(const cv::Mat& grey, const TextureFrame& frame,
                            const std::vector<Eigen::Vector2d>& image_vertices, int* outside) {
  return sampleBilinear(grey, warpPositions(frame, image_vertices), outside);
}

cv::Mat textureToImage(const TextureFrame& frame, const Eigen::VectorXf& texture, float background,
                       int channel) {
  const int n = frame.pixelCount();
  if (n == 0 || texture.size() % n != 0 || channel < 0 || (channel + 1) * n > texture.size())
    throw Error("texture size does not match the frame");
  cv::Mat img(frame.height, frame.width, CV_32F, cv::Scalar(background));
  for (int i = 0; i < n; ++i)
    img.at<float>(frame.pixels[i].y(), frame.pixels[i].x()) = texture[channel * n + i];
  return img;
}

}  // namespace aam25d
