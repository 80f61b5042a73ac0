#include "builder/model_pictures.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/atomic_file.h"
#include "common/created_folders.h"
#include "common/error.h"
#include "common/pdm.h"
#include "common/texture_frame.h"
#include "common/warp.h"

namespace aam25d {

namespace fs = std::filesystem;

namespace {

void writePng(const std::string& path, const cv::Mat& image) {
  writePathAtomically(path, [&](const std::string& tmp) {
    if (!cv::imwrite(tmp, image)) throw Error(path, "cannot write the image");
  });
}

// One panel: the projected mesh of shape p, drawn into a square tile around the mean's box.
void drawMesh(cv::Mat& tile, const std::vector<Eigen::Vector2d>& pts,
              const std::vector<Eigen::Vector3i>& triangles, const Eigen::Vector2d& lo,
              double scale) {
  auto at = [&](int k) {
    return cv::Point2d((pts[k].x() - lo.x()) * scale, (pts[k].y() - lo.y()) * scale);
  };
  for (const auto& t : triangles)
    for (int e = 0; e < 3; ++e)
      cv::line(tile, at(t[e]), at(t[(e + 1) % 3]), cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
  for (size_t k = 0; k < pts.size(); ++k)
    cv::circle(tile, at(static_cast<int>(k)), 2, cv::Scalar(30, 30, 200), cv::FILLED, cv::LINE_AA);
}

cv::Mat shapeModesFigure(const Model& m) {
  const int modes = std::min(3, m.pdm.modeCount());
  const int tile = 240, margin = 20;
  const std::vector<Eigen::Vector2d> mean = projectedMesh(m, {}, m.base_pose);
  Eigen::Vector2d lo = mean[0], hi = mean[0];
  for (const auto& p : mean) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Leave room for +-3 sigma deformations.
  const Eigen::Vector2d pad = 0.35 * (hi - lo);
  lo -= pad;
  hi += pad;
  const double scale = (tile - 2.0 * margin) / (hi - lo).maxCoeff();
  lo -= Eigen::Vector2d::Constant(margin / scale);
  cv::Mat fig(std::max(modes, 1) * tile, 3 * tile, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int i = 0; i < std::max(modes, 1); ++i)
    for (int c = 0; c < 3; ++c) {
      Eigen::VectorXd p = Eigen::VectorXd::Zero(m.pdm.modeCount());
      if (modes > 0) p[i] = (c - 1) * 3.0 * std::sqrt(m.pdm.variances[i]);
      cv::Mat panel = fig(cv::Rect(c * tile, i * tile, tile, tile));
      drawMesh(panel, projectedMesh(m, p, m.base_pose), m.triangles, lo, scale);
      const std::string label = modes == 0 ? "mean"
                                           : "mode " + std::to_string(i + 1) +
                                                 (c == 0   ? ": -3 sd"
                                                  : c == 1 ? ": mean"
                                                           : ": +3 sd");
      cv::putText(panel, label, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
  return fig;
}

// A texture vector as an 8-bit frame image, its channels side by side, left to right;
// `centred` maps [-max|v|, max|v|] to [0, 255] (over all channels, so that they compare).
cv::Mat textureImage(const TextureFrame& frame, const Eigen::VectorXd& v, bool centred) {
  Eigen::VectorXf values = v.cast<float>();
  if (centred) {
    const float extent = std::max(1e-12f, values.cwiseAbs().maxCoeff());
    values = (values.array() / extent * 127.5f + 127.5f).matrix();
  }
  const int channels = static_cast<int>(values.size() / std::max(1, frame.pixelCount()));
  std::vector<cv::Mat> tiles;
  for (int c = 0; c < channels; ++c) {
    cv::Mat tile;
    textureToImage(frame, values, centred ? 127.5f : 0.f, c).convertTo(tile, CV_8U);
    tiles.push_back(tile);
  }
  cv::Mat out;
  cv::hconcat(tiles, out);
  cv::resize(out, out, cv::Size(), 2, 2, cv::INTER_NEAREST);
  return out;
}

std::string meshObj(const Model& m) {
  std::string s = "# aam25d mean shape (mm, PDM frame)\n";
  const Points3 P = shapeToPoints(m.pdm.s0);
  char buf[96];
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    std::snprintf(buf, sizeof buf, "v %.6f %.6f %.6f\n", P(0, i), P(1, i), P(2, i));
    s += buf;
  }
  for (const auto& t : m.triangles)
    s += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " +
         std::to_string(t[2] + 1) + "\n";
  return s;
}

std::string meshPly(const Model& m) {
  const Points3 P = shapeToPoints(m.pdm.s0);
  std::string s = "ply\nformat ascii 1.0\ncomment aam25d mean shape, mm\nelement vertex " +
                  std::to_string(P.cols()) +
                  "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                  std::to_string(m.triangles.size()) +
                  "\nproperty list uchar int vertex_indices\nend_header\n";
  char buf[96];
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    std::snprintf(buf, sizeof buf, "%.6f %.6f %.6f\n", P(0, i), P(1, i), P(2, i));
    s += buf;
  }
  for (const auto& t : m.triangles)
    s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
         "\n";
  return s;
}

}  // namespace

std::vector<std::string> writeModelPictures(const Model& model, const std::string& dir,
                                            int appearance_modes) {
  CreatedFolders created(dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) throw Error(dir, "cannot create the output folder");
  std::vector<std::string> written;
  auto path = [&](const std::string& name) { return (fs::path(dir) / name).string(); };

  writePng(path("shape_modes.png"), shapeModesFigure(model));
  written.push_back(path("shape_modes.png"));
  if (!model.appearance.empty()) {
    const TextureFrame frame = textureFrameOf(model);
    // Grey levels as they are; a feature image's values (signed, or below 1) centred.
    writePng(path("mean_appearance.png"),
             textureImage(frame, model.appearance.mean, model.features != FeatureType::kGrey));
    written.push_back(path("mean_appearance.png"));
    for (int k = 0; k < std::min(appearance_modes, model.appearance.modeCount()); ++k) {
      const std::string name = "appearance_mode_" + std::to_string(k + 1) + ".png";
      writePng(path(name), textureImage(frame, model.appearance.modes.col(k), true));
      written.push_back(path(name));
    }
  }
  for (const auto& [name, text] :
       {std::pair<std::string, std::string>{"mean_shape.obj", meshObj(model)},
        {"mean_shape.ply", meshPly(model)}}) {
    writeFileAtomically(path(name), [&](std::ostream& o) { o << text; });
    written.push_back(path(name));
  }
  created.keep();
  return written;
}

}  // namespace aam25d
