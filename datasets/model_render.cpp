#include "datasets/model_render.h"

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
  return posedInstance(model, instance.p, offset);
}

// A texture-frame position as the renderer's UV (OBJ convention, pixel centres).
Eigen::Vector2d frameUv(const Eigen::Vector2d& f, const cv::Size& texture_size) {
  return {(f.x() + 0.5) / texture_size.width, 1.0 - (f.y() + 0.5) / texture_size.height};
}

double cross2(const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
  return u.x() * v.y() - u.y() * v.x();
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
  for (const auto& [ends, t] : outlineEdges(triangles)) {
    const Eigen::Vector3i& tri = triangles[t];
    const Eigen::Vector2d &a = g.vertices[tri[0]], &b = g.vertices[tri[1]], &c = g.vertices[tri[2]];
    const int i = ends[0], j = ends[1];
    const Eigen::Vector2d vi = g.vertices[i], vj = g.vertices[j];
    const Eigen::Vector2d along = (vj - vi).normalized();
    Eigen::Vector2d out(along.y(), -along.x());
    if (out.dot((a + b + c) / 3 - vi) > 0) out = -out;  // away from the triangle
    const Eigen::Vector2d outer[2] = {vi + reach * (out - along), vj + reach * (out + along)};
    Eigen::Vector2d w[2];
    if (!affineCoordinates(a, b, c, outer[0], &w[0]) ||
        !affineCoordinates(a, b, c, outer[1], &w[1]))
      continue;
    const int oi = static_cast<int>(mesh->vertices.cols()), oj = oi + 1;
    mesh->vertices.conservativeResize(3, oi + 2);
    for (int e = 0; e < 2; ++e) {
      mesh->vertices.col(oi + e) = (1 - w[e].x() - w[e].y()) * mesh->vertices.col(tri[0]) +
                                   w[e].x() * mesh->vertices.col(tri[1]) +
                                   w[e].y() * mesh->vertices.col(tri[2]);
      mesh->uv.push_back(frameUv(outer[e], texture_size));
    }
    // Wound as the edge's triangle is, so that back-face culling treats the strip alike.
    const bool flip = (cross2(b - a, c - a) > 0) != (cross2(vj - vi, outer[1] - vi) > 0);
    mesh->triangles.push_back(flip ? Eigen::Vector3i(i, oj, j) : Eigen::Vector3i(i, j, oj));
    mesh->triangles.push_back(flip ? Eigen::Vector3i(i, oi, oj) : Eigen::Vector3i(i, oj, oi));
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
  for (const Eigen::Vector2d& f : g.vertices) mesh.uv.push_back(frameUv(f, texture.size()));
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
