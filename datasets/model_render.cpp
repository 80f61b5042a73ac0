#include "datasets/model_render.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/texture_frame.h"
#include "common/warp.h"
#include "common/warp_jacobian.h"

namespace aam25d {
namespace {

Eigen::VectorXd instanceShape(const Model& model, const ModelInstance& instance) {
  const RigidTransform offset = model.base_pose.inverse() * instance.pose;
  return pdmInstance(model.pdm, instance.p, {}, poseOffsetShape(model.pdm.s0, offset));
}

// The outline band's geometry (BaseMeshGeometry::band), for rendering: per outline edge a strip
// of two triangles reaching past the band, in the plane of the edge's triangle, its points the
// affine combinations of that triangle's vertices the frame's band pixels use. The strips
// overlap at the outline's corners, where the frame takes the first nearest edge: the render
// there is close to the model's warp, not equal to it.
void addOutlineBandStrips(const BaseMeshGeometry& g, const cv::Size& texture_size,
                          TexturedMesh* mesh) {
  const std::vector<Eigen::Vector3i> triangles = mesh->triangles;
  const double reach = g.band + 1.5;  // past the last band pixel's centre
  auto uvOf = [&](const Eigen::Vector2d& f) {
    return Eigen::Vector2d((f.x() + 0.5) / texture_size.width,
                           1.0 - (f.y() + 0.5) / texture_size.height);
  };
  for (const auto& [ends, t] : outlineEdges(triangles)) {
    const Eigen::Vector3i& tri = triangles[t];
    const Eigen::Vector2d& a = g.vertices[tri[0]];
    Eigen::Matrix2d edges;
    edges << g.vertices[tri[1]] - a, g.vertices[tri[2]] - a;
    if (!(std::abs(edges.determinant()) > 1e-12)) continue;
    const Eigen::Matrix2d to_bary = edges.inverse();
    const int i = ends[0], j = ends[1];
    const int k = tri[0] != i && tri[0] != j   ? tri[0]
                  : tri[1] != i && tri[1] != j ? tri[1]
                                               : tri[2];
    const Eigen::Vector2d vi = g.vertices[i], vj = g.vertices[j];
    const Eigen::Vector2d along = (vj - vi).normalized();
    Eigen::Vector2d out(along.y(), -along.x());
    if (out.dot(g.vertices[k] - vi) > 0) out = -out;
    const Eigen::Vector2d oi = vi + reach * (out - along), oj = vj + reach * (out + along);
    const int first = static_cast<int>(mesh->vertices.cols());
    mesh->vertices.conservativeResize(3, first + 2);
    int n = first;
    for (const Eigen::Vector2d& f : {oi, oj}) {
      const Eigen::Vector2d w = to_bary * (f - a);
      mesh->vertices.col(n++) = (1 - w.x() - w.y()) * mesh->vertices.col(tri[0]) +
                                w.x() * mesh->vertices.col(tri[1]) +
                                w.y() * mesh->vertices.col(tri[2]);
      mesh->uv.push_back(uvOf(f));
    }
    // Wound as the edge's triangle is, so that back-face culling treats the strip alike.
    const auto cross = [&](int p, int q, int r) {
      const auto at = [&](int idx) -> Eigen::Vector2d {
        return idx < static_cast<int>(g.vertices.size()) ? g.vertices[idx]
                                                         : (idx == first ? oi : oj);
      };
      const Eigen::Vector2d u = at(q) - at(p), v = at(r) - at(p);
      return u.x() * v.y() - u.y() * v.x();
    };
    const bool flip = (cross(tri[0], tri[1], tri[2]) > 0) != (cross(i, j, first + 1) > 0);
    mesh->triangles.push_back(flip ? Eigen::Vector3i(i, first + 1, j)
                                   : Eigen::Vector3i(i, j, first + 1));
    mesh->triangles.push_back(flip ? Eigen::Vector3i(i, first, first + 1)
                                   : Eigen::Vector3i(i, first + 1, first));
  }
}

}  // namespace

cv::Mat modelTexture(const Model& model, const Eigen::VectorXd& lambda) {
  if (model.appearance.empty()) throw Error("the model has no appearance to render");
  const TextureFrame frame = textureFrameOf(model);
  const AppearanceModel& a = model.appearance;
  Eigen::VectorXd tex = a.mean;
  if (lambda.size()) {
    if (lambda.size() != a.modes.cols() + 2)
      throw Error("renderModelInstance: lambda needs " + std::to_string(a.modes.cols() + 2) +
                  " entries");
    tex += a.modes * lambda.head(a.modes.cols()) + a.gain_offset * lambda.tail(2);
  }
  cv::Mat value = textureToImage(frame, tex.cast<float>(), 0.f);
  cv::Mat known(value.size(), CV_8U, cv::Scalar(0));
  for (const Eigen::Vector2i& p : frame.pixels) known.at<uint8_t>(p.y(), p.x()) = 1;
  // Grow the texture outwards: each unknown pixel next to known ones takes their mean.
  for (int pass = 0; pass < 4; ++pass) {
    cv::Mat next_value = value.clone(), next_known = known.clone();
    for (int y = 0; y < value.rows; ++y)
      for (int x = 0; x < value.cols; ++x) {
        if (known.at<uint8_t>(y, x)) continue;
        double sum = 0;
        int count = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= value.cols || yy >= value.rows) continue;
            if (!known.at<uint8_t>(yy, xx)) continue;
            sum += value.at<float>(yy, xx);
            ++count;
          }
        if (count) {
          next_value.at<float>(y, x) = static_cast<float>(sum / count);
          next_known.at<uint8_t>(y, x) = 1;
        }
      }
    value = next_value;
    known = next_known;
  }
  cv::Mat grey8, bgr;
  value.convertTo(grey8, CV_8U);
  cv::cvtColor(grey8, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

Points3 instanceCameraPoints(const Model& model, const ModelInstance& instance) {
  const Eigen::VectorXd s = instanceShape(model, instance);
  const int v = model.pdm.vertexCount();
  Points3 P(3, v);
  for (int k = 0; k < v; ++k)
    P.col(k) = model.base_pose.apply(Eigen::Vector3d(s[k], s[v + k], s[2 * v + k]));
  return P;
}

std::vector<Eigen::Vector2d> instanceLandmarks(const Model& model, const ModelInstance& instance) {
  const Points3 P = instanceCameraPoints(model, instance);
  std::vector<Eigen::Vector2d> out;
  for (int k = 0; k < P.cols(); ++k) out.push_back(projectPoint(model.camera, P.col(k)));
  return out;
}

cv::Mat renderModelInstance(const Model& model, const ModelInstance& instance,
                            const cv::Mat& background, MeshRenderParams params) {
  const cv::Mat texture = modelTexture(model, instance.lambda);
  TexturedMesh mesh;
  mesh.vertices = instanceCameraPoints(model, instance);
  mesh.triangles = model.triangles;
  const BaseMeshGeometry& g = model.base_mesh;
  for (const Eigen::Vector2d& f : g.vertices)
    mesh.uv.emplace_back((f.x() + 0.5) / texture.cols, 1.0 - (f.y() + 0.5) / texture.rows);
  if (g.band > 0) addOutlineBandStrips(g, texture.size(), &mesh);
  const Camera& camera = model.camera;
  cv::Mat full = background.empty()
                     ? cv::Mat(camera.height, camera.width, CV_8UC3, params.background)
                     : background.clone();
  // Render only the face's bounding box (plus a margin for the blur): a camera cropped to a
  // window is the same camera with its principal point moved, distortion included.
  Eigen::Vector2d lo(camera.width, camera.height), hi(0, 0);
  for (int k = 0; k < mesh.vertices.cols(); ++k) {
    if (mesh.vertices(2, k) <= 0) continue;
    const Eigen::Vector2d p = projectPoint(camera, mesh.vertices.col(k));
    if (!p.allFinite()) continue;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const int margin = 8 + static_cast<int>(std::ceil(3 * params.blur_sigma));
  const cv::Rect window = cv::Rect(cv::Point(static_cast<int>(std::floor(lo.x())) - margin,
                                             static_cast<int>(std::floor(lo.y())) - margin),
                                   cv::Point(static_cast<int>(std::ceil(hi.x())) + margin + 1,
                                             static_cast<int>(std::ceil(hi.y())) + margin + 1)) &
                          cv::Rect(0, 0, camera.width, camera.height);
  if (window.area() == 0) return full;
  Camera crop = camera;
  crop.K(0, 2) -= window.x;
  crop.K(1, 2) -= window.y;
  crop.width = window.width;
  crop.height = window.height;
  params.background_image = full(window).clone();
  params.undistortion = nullptr;
  renderTexturedMesh(crop, RigidTransform{}, mesh, mesh.vertices, texture, params)
      .copyTo(full(window));
  return full;
}

}  // namespace aam25d
