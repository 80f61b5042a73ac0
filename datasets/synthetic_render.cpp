#include "datasets/synthetic_render.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>

#include "common/error.h"
#include "common/projection.h"
#include "common/triangle_raster.h"

namespace aam25d {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void checkCamera(const Camera& camera, const char* what) {
  if (camera.width <= 0 || camera.height <= 0) {
    throw Error(what, "the camera has no image size (" + std::to_string(camera.width) + "x" +
                          std::to_string(camera.height) + ")");
  }
}

// The map to use for `camera`: the caller's, or a local one when there is distortion.
const UndistortionMap& mapFor(const Camera& camera, const UndistortionMap* given,
                              UndistortionMap* local, const char* what) {
  if (given) {
    if (given->width != camera.width || given->height != camera.height ||
        given->identity != !camera.hasDistortion()) {
      throw Error(what, "the undistortion map was built for another camera");
    }
    return *given;
  }
  *local = makeUndistortionMap(camera);
  return *local;
}

// Pinhole position of the sample at `offset` (pixels) from the centre of pixel (x, y).
Eigen::Vector2d samplePosition(const UndistortionMap& map, int x, int y,
                               const Eigen::Vector2d& offset) {
  if (map.identity) return Eigen::Vector2d(x, y) + offset;
  const size_t i = static_cast<size_t>(y) * map.width + x;
  return map.pinhole[i] + map.jacobian[i] * offset;
}

// Offsets of an n x n grid of samples inside a pixel (box filter).
std::vector<Eigen::Vector2d> subsampleOffsets(int n) {
  std::vector<Eigen::Vector2d> offsets;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      offsets.emplace_back((i + 0.5) / n - 0.5, (j + 0.5) / n - 0.5);
    }
  }
  return offsets;
}

// n x n samples on the "n-rooks" sheared grid: one per cell of the n x n grid and each in its own
// of the n^2 columns and rows. An axis-aligned edge then gets n^2 coverage levels instead of n,
// which matters for sub-pixel corner positions (a plain grid quantises them to 1/n pixel).
std::vector<Eigen::Vector2d> nRooksOffsets(int n) {
  std::vector<Eigen::Vector2d> offsets;
  const double N = static_cast<double>(n) * n;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      offsets.emplace_back((i * n + j + 0.5) / N - 0.5, (j * n + i + 0.5) / N - 0.5);
    }
  }
  return offsets;
}

// Pinhole pixel -> normalised ray (x, y, 1): the camera model's inverse pinhole, no distortion.
Eigen::Vector3d pinholeRay(const Eigen::Matrix3d& K, const Eigen::Vector2d& p) {
  return distortedFromPixel(K, p).homogeneous();
}

cv::Vec3f bilinear3(const cv::Mat& image, double x, double y) {
  x = std::clamp(x, 0.0, image.cols - 1.0);
  y = std::clamp(y, 0.0, image.rows - 1.0);
  const int x0 = std::min(static_cast<int>(x), image.cols - 2 < 0 ? 0 : image.cols - 2);
  const int y0 = std::min(static_cast<int>(y), image.rows - 2 < 0 ? 0 : image.rows - 2);
  const int x1 = std::min(x0 + 1, image.cols - 1), y1 = std::min(y0 + 1, image.rows - 1);
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const cv::Vec3f& a = image.at<cv::Vec3f>(y0, x0);
  const cv::Vec3f& b = image.at<cv::Vec3f>(y0, x1);
  const cv::Vec3f& c = image.at<cv::Vec3f>(y1, x0);
  const cv::Vec3f& d = image.at<cv::Vec3f>(y1, x1);
  return (a * (1 - ax) + b * ax) * (1 - ay) + (c * (1 - ax) + d * ax) * ay;
}

void blurNoiseAndStore(cv::Mat accum, double blur, double sigma, uint32_t seed, cv::Mat* out) {
  if (blur > 0) cv::GaussianBlur(accum, accum, cv::Size(0, 0), blur, blur, cv::BORDER_REPLICATE);
  cv::Mat noisy = accum;
  if (sigma > 0) {
    cv::Mat noise(accum.size(), accum.type());
    cv::RNG rng(seed ? seed : 0x9e3779b9u);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
    noisy = accum + noise;
  }
  noisy.convertTo(*out, accum.channels() == 3 ? CV_8UC3 : CV_8UC1);  // rounds and saturates
}

// Per-vertex Lambert factor for a light at the camera centre.
std::vector<double> vertexShading(const TexturedMesh& mesh, const Points3& cam, double shading) {
  std::vector<double> shade(cam.cols(), 1.0);
  if (shading <= 0) return shade;
  Points3 normals = Points3::Zero(3, cam.cols());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d n = (cam.col(t[1]) - cam.col(t[0])).cross(cam.col(t[2]) - cam.col(t[0]));
    for (int k = 0; k < 3; ++k) normals.col(t[k]) += n;  // area-weighted
  }
  for (Eigen::Index i = 0; i < cam.cols(); ++i) {
    const double len = normals.col(i).norm() * cam.col(i).norm();
    const double lambert = len > 0 ? std::max(0.0, -normals.col(i).dot(cam.col(i)) / len) : 0.0;
    shade[i] = (1.0 - shading) + shading * lambert;
  }
  return shade;
}

}  // namespace

UndistortionMap makeUndistortionMap(const Camera& camera) {
  checkCamera(camera, "undistortion map");
  UndistortionMap map;
  map.width = camera.width;
  map.height = camera.height;
  map.identity = !camera.hasDistortion();
  if (map.identity) return map;
  const int w = camera.width, h = camera.height;
  map.pinhole.resize(static_cast<size_t>(w) * h);
  map.jacobian.resize(map.pinhole.size());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      map.pinhole[static_cast<size_t>(y) * w + x] = undistortPixel(camera, Eigen::Vector2d(x, y));
    }
  }
  // The distortion is smooth, so differences of neighbouring pixels give its Jacobian to far
  // better than the sub-pixel offsets need.
  auto at = [&](int x, int y) { return map.pinhole[static_cast<size_t>(y) * w + x]; };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int xa = std::max(x - 1, 0), xb = std::min(x + 1, w - 1);
      const int ya = std::max(y - 1, 0), yb = std::min(y + 1, h - 1);
      Eigen::Matrix2d J;
      J.col(0) = xb > xa ? Eigen::Vector2d((at(xb, y) - at(xa, y)) / (xb - xa))
                         : Eigen::Vector2d(1.0, 0.0);
      J.col(1) = yb > ya ? Eigen::Vector2d((at(x, yb) - at(x, ya)) / (yb - ya))
                         : Eigen::Vector2d(0.0, 1.0);
      map.jacobian[static_cast<size_t>(y) * w + x] = J;
    }
  }
  return map;
}

namespace {

void checkMeshRenderInputs(const Camera& camera, const TexturedMesh& mesh, const Points3& vertices,
                           const cv::Mat& texture, const MeshRenderParams& params,
                           const char* what) {
  checkCamera(camera, what);
  if (vertices.cols() != static_cast<Eigen::Index>(mesh.numVertices()) ||
      mesh.uv.size() != mesh.numVertices()) {
    throw Error(what, "vertex array has " + std::to_string(vertices.cols()) +
                          " vertices, the mesh " + std::to_string(mesh.numVertices()) + " (with " +
                          std::to_string(mesh.uv.size()) + " UVs)");
  }
  if (texture.empty() || texture.depth() != CV_8U ||
      (texture.channels() != 3 && texture.channels() != 1)) {
    throw Error(what, "the texture must be a non-empty 8-bit BGR or grey image");
  }
  if (params.supersample < 1) throw Error(what, "supersample must be at least 1");
  if (!params.background_image.empty() &&
      (params.background_image.size() != cv::Size(camera.width, camera.height) ||
       params.background_image.type() != CV_8UC3)) {
    throw Error(what, "the background image must be CV_8UC3 of the camera's size");
  }
}

// Vertices in the camera frame and on the pinhole image; lo/hi bound those in front.
struct PinholeMesh {
  Points3 cam;
  std::vector<Eigen::Vector2d> pin;
  std::vector<bool> valid;
  Eigen::Vector2d lo{kInf, kInf}, hi{-kInf, -kInf};
};

PinholeMesh projectToPinhole(const Camera& camera, const RigidTransform& pose,
                             const Points3& vertices) {
  const Eigen::Index nv = vertices.cols();
  PinholeMesh m;
  m.cam.resize(3, nv);
  m.pin.resize(nv);
  m.valid.resize(nv);
  for (Eigen::Index i = 0; i < nv; ++i) {
    m.cam.col(i) = pose.apply(vertices.col(i));
    m.valid[i] = m.cam(2, i) > 1e-6;
    if (!m.valid[i]) continue;
    m.pin[i] = (camera.K * (m.cam.col(i) / m.cam(2, i))).head<2>();
    m.lo = m.lo.cwiseMin(m.pin[i]);
    m.hi = m.hi.cwiseMax(m.pin[i]);
  }
  return m;
}

// The background colour of output pixel (x, y).
struct Background {
  const cv::Mat& image;  // CV_8UC3 of the camera's size, or empty
  cv::Vec3f constant;
  cv::Vec3f operator()(int x, int y) const {
    if (image.empty()) return constant;
    const cv::Vec3b& b = image.at<cv::Vec3b>(y, x);
    return cv::Vec3f(b[0], b[1], b[2]);
  }
};

// The supersampled pinhole grid the triangles are drawn into: sample (i, j) sits at pinhole
// pixel origin + (i, j) / S.
struct SampleGrid {
  Eigen::Vector2d origin;
  int gw = 0, gh = 0;
  cv::Mat color;  // premultiplied by coverage
  cv::Mat alpha;
  cv::Mat zbuf;
};

// Draws the mesh's triangles (perspective-correct texture and shading, z-buffered) into a grid
// covering [lo, hi].
SampleGrid drawMesh(const TexturedMesh& mesh, const PinholeMesh& pm,
                    const std::vector<double>& shade, const cv::Mat& tex, bool cull_back_faces,
                    int S, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  SampleGrid grid;
  // The origin's offset makes a distortion-free render sample exactly the box-filter positions of
  // each output pixel.
  grid.origin = (lo.array().floor() - 1.0 + 0.5 / S - 0.5).matrix();
  grid.gw = static_cast<int>(std::ceil((hi.x() - grid.origin.x()) * S)) + 3;
  grid.gh = static_cast<int>(std::ceil((hi.y() - grid.origin.y()) * S)) + 3;
  grid.color = cv::Mat(grid.gh, grid.gw, CV_32FC3, cv::Scalar::all(0));
  grid.alpha = cv::Mat(grid.gh, grid.gw, CV_32F, cv::Scalar(0));
  grid.zbuf = cv::Mat(grid.gh, grid.gw, CV_64F, cv::Scalar(kInf));
  const RasterWindow window{0, 0, grid.gw, grid.gh};
  const Points3& cam = pm.cam;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const int a = t[0], b = t[1], c = t[2];
    if (!pm.valid[a] || !pm.valid[b] || !pm.valid[c]) continue;
    if (cull_back_faces) {
      const Eigen::Vector3d n = (cam.col(b) - cam.col(a)).cross(cam.col(c) - cam.col(a));
      if (n.dot(cam.col(a)) >= 0) continue;
    }
    const Eigen::Vector2d g0 = S * (pm.pin[a] - grid.origin), g1 = S * (pm.pin[b] - grid.origin),
                          g2 = S * (pm.pin[c] - grid.origin);
    const double iz[3] = {1.0 / cam(2, a), 1.0 / cam(2, b), 1.0 / cam(2, c)};
    const Eigen::Vector2d uv[3] = {mesh.uv[a], mesh.uv[b], mesh.uv[c]};
    const double sh[3] = {shade[a], shade[b], shade[c]};
    // Grid samples inside the triangle (no tolerance: a sample on a shared edge is drawn by
    // both triangles, the depth test keeps the first).
    rasteriseTriangle(g0, g1, g2, window, 0.0, 1e-12, [&](int x, int y, const Eigen::Vector3d& l) {
      const double w0 = l[0] * iz[0], w1 = l[1] * iz[1], w2 = l[2] * iz[2];
      const double wsum = w0 + w1 + w2;
      const double z = 1.0 / wsum;
      double& zb = grid.zbuf.at<double>(y, x);
      if (z >= zb) return;
      zb = z;
      // Perspective-correct: attributes are linear in screen space only after division by z.
      const Eigen::Vector2d q = (w0 * uv[0] + w1 * uv[1] + w2 * uv[2]) / wsum;
      const double s = (w0 * sh[0] + w1 * sh[1] + w2 * sh[2]) / wsum;
      const cv::Vec3f texel =
          bilinear3(tex, q.x() * tex.cols - 0.5, (1.0 - q.y()) * tex.rows - 0.5);
      grid.color.at<cv::Vec3f>(y, x) = texel * static_cast<float>(s);
      grid.alpha.at<float>(y, x) = 1.0f;
    });
  }
  return grid;
}

// Each output pixel: the mean of its S x S samples (through the distortion map) of the grid
// over the background; `depth_out`, when not empty, the nearest grid depth at its centre.
void resampleGrid(const SampleGrid& grid, const UndistortionMap& map, int S,
                  const Background& background, cv::Mat* accum, cv::Mat* depth_out) {
  const int gw = grid.gw, gh = grid.gh;
  const std::vector<Eigen::Vector2d> offsets = subsampleOffsets(S);
  const float inv_n = 1.0f / static_cast<float>(offsets.size());
  for (int y = 0; y < accum->rows; ++y) {
    for (int x = 0; x < accum->cols; ++x) {
      const cv::Vec3f bg = background(x, y);
      cv::Vec3f sum(0, 0, 0);
      for (const Eigen::Vector2d& o : offsets) {
        const Eigen::Vector2d g = S * (samplePosition(map, x, y, o) - grid.origin);
        if (g.x() < 0 || g.y() < 0 || g.x() > gw - 1 || g.y() > gh - 1) {
          sum += bg;
          continue;
        }
        const int gx = std::min(static_cast<int>(g.x()), gw - 2);
        const int gy = std::min(static_cast<int>(g.y()), gh - 2);
        const float ax = static_cast<float>(g.x() - gx), ay = static_cast<float>(g.y() - gy);
        const float k00 = (1 - ax) * (1 - ay), k10 = ax * (1 - ay), k01 = (1 - ax) * ay,
                    k11 = ax * ay;
        const cv::Mat& color = grid.color;
        const cv::Mat& alpha = grid.alpha;
        const cv::Vec3f c =
            color.at<cv::Vec3f>(gy, gx) * k00 + color.at<cv::Vec3f>(gy, gx + 1) * k10 +
            color.at<cv::Vec3f>(gy + 1, gx) * k01 + color.at<cv::Vec3f>(gy + 1, gx + 1) * k11;
        const float al = alpha.at<float>(gy, gx) * k00 + alpha.at<float>(gy, gx + 1) * k10 +
                         alpha.at<float>(gy + 1, gx) * k01 + alpha.at<float>(gy + 1, gx + 1) * k11;
        sum += c + bg * (1.0f - al);
      }
      accum->at<cv::Vec3f>(y, x) = sum * inv_n;
      if (!depth_out->empty()) {
        const Eigen::Vector2d g =
            S * (samplePosition(map, x, y, Eigen::Vector2d::Zero()) - grid.origin);
        if (g.x() >= 0 && g.y() >= 0 && g.x() <= gw - 1 && g.y() <= gh - 1) {
          const int gx = std::min(static_cast<int>(g.x()), gw - 2);
          const int gy = std::min(static_cast<int>(g.y()), gh - 2);
          const cv::Mat& zbuf = grid.zbuf;
          depth_out->at<double>(y, x) =
              std::min({zbuf.at<double>(gy, gx), zbuf.at<double>(gy, gx + 1),
                        zbuf.at<double>(gy + 1, gx), zbuf.at<double>(gy + 1, gx + 1)});
        }
      }
    }
  }
}

}  // namespace

cv::Mat renderTexturedMesh(const Camera& camera, const RigidTransform& pose,
                           const TexturedMesh& mesh, const Points3& vertices,
                           const cv::Mat& texture, const MeshRenderParams& params, cv::Mat* depth) {
  const char* what = "mesh render";
  checkMeshRenderInputs(camera, mesh, vertices, texture, params, what);
  const int W = camera.width, H = camera.height, S = params.supersample;
  UndistortionMap local;
  const UndistortionMap& map = mapFor(camera, params.undistortion, &local, what);

  cv::Mat tex;
  if (texture.channels() == 1) {
    cv::cvtColor(texture, tex, cv::COLOR_GRAY2BGR);
    tex.convertTo(tex, CV_32FC3);
  } else {
    texture.convertTo(tex, CV_32FC3);
  }

  const PinholeMesh pm = projectToPinhole(camera, pose, vertices);
  const std::vector<double> shade = vertexShading(mesh, pm.cam, params.shading);

  // Pinhole region the output can see, intersected with the mesh's extent.
  Eigen::Vector2d view_lo(0, 0), view_hi(W - 1, H - 1);
  if (!map.identity) {
    view_lo = Eigen::Vector2d(kInf, kInf);
    view_hi = -view_lo;
    for (const Eigen::Vector2d& p : map.pinhole) {
      view_lo = view_lo.cwiseMin(p);
      view_hi = view_hi.cwiseMax(p);
    }
  }
  const Eigen::Vector2d lo = pm.lo.cwiseMax(view_lo - Eigen::Vector2d(2, 2));
  const Eigen::Vector2d hi = pm.hi.cwiseMin(view_hi + Eigen::Vector2d(2, 2));

  cv::Mat accum(H, W, CV_32FC3);
  cv::Mat depth_out;
  if (depth) depth_out = cv::Mat(H, W, CV_64F, cv::Scalar(kInf));
  const Background background{
      params.background_image,
      cv::Vec3f(static_cast<float>(params.background[0]), static_cast<float>(params.background[1]),
                static_cast<float>(params.background[2]))};
  if (!(lo.array() <= hi.array()).all()) {
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) accum.at<cv::Vec3f>(y, x) = background(x, y);
    }
  } else {
    const SampleGrid grid = drawMesh(mesh, pm, shade, tex, params.cull_back_faces, S, lo, hi);
    resampleGrid(grid, map, S, background, &accum, &depth_out);
  }
  cv::Mat out;
  blurNoiseAndStore(accum, params.blur_sigma, params.noise_sigma, params.noise_seed, &out);
  if (depth) *depth = depth_out;
  return out;
}

std::vector<Eigen::Vector3d> chessboardCornerPoints(cv::Size inner_corners, double square_mm) {
  std::vector<Eigen::Vector3d> points;
  for (int r = 0; r < inner_corners.height; ++r) {
    for (int c = 0; c < inner_corners.width; ++c) {
      points.emplace_back(c * square_mm, r * square_mm, 0.0);
    }
  }
  return points;
}

std::vector<Eigen::Vector2d> chessboardCornerPixels(const Camera& camera,
                                                    const RigidTransform& board_pose,
                                                    cv::Size inner_corners, double square_mm) {
  std::vector<Eigen::Vector2d> pixels;
  for (const Eigen::Vector3d& X : chessboardCornerPoints(inner_corners, square_mm)) {
    pixels.push_back(projectPoint(camera, board_pose.apply(X)));
  }
  return pixels;
}

cv::Mat renderChessboard(const Camera& camera, const RigidTransform& board_pose,
                         cv::Size inner_corners, double square_mm,
                         const ChessboardRenderParams& params) {
  const char* what = "chessboard render";
  checkCamera(camera, what);
  if (inner_corners.width < 1 || inner_corners.height < 1 || !(square_mm > 0)) {
    throw Error(what, "needs at least one inner corner and a positive square size");
  }
  if (params.supersample < 1) throw Error(what, "supersample must be at least 1");
  const int W = camera.width, H = camera.height;
  if (!params.background_image.empty() && (params.background_image.size() != cv::Size(W, H) ||
                                           params.background_image.type() != CV_8UC1)) {
    throw Error(what, "the background image must be CV_8UC1 of the camera's size");
  }
  UndistortionMap local;
  const UndistortionMap& map = mapFor(camera, params.undistortion, &local, what);

  const Eigen::Vector3d n = board_pose.R.col(2);
  const double nt = n.dot(board_pose.t);
  const double s = square_mm, m = params.margin_squares * square_mm;
  const double sq_x0 = -s, sq_x1 = inner_corners.width * s;
  const double sq_y0 = -s, sq_y1 = inner_corners.height * s;
  const std::vector<Eigen::Vector2d> offsets = nRooksOffsets(params.supersample);
  // Which uniform region of the board plane the ray through pinhole position p meets, or
  // kMixed: 0 = behind the camera or parallel, 1-4 = beyond one side of the outer border, 5 + k
  // = square k of the checkered area. Each region is convex, and so is a pixel's footprint (the
  // samples lie in the parallelogram J [-1/2, 1/2]^2 around its centre, mapped to the board by
  // one homography when all of it is in front): if its four corners meet one region, every
  // sample does, and the pixel needs one shade instead of n^2 (the sum below stays the same).
  constexpr long kMixed = -1;
  const long columns = inner_corners.width + 1;
  auto region = [&](const Eigen::Vector2d& p) -> long {
    const Eigen::Vector3d d = pinholeRay(camera.K, p);
    const double nd = n.dot(d);
    const double lambda = std::abs(nd) > 1e-12 ? nt / nd : -1.0;
    if (lambda <= 0) return 0;
    const Eigen::Vector3d b = board_pose.R.transpose() * (lambda * d - board_pose.t);
    if (b.x() < sq_x0 - m) return 1;
    if (b.x() > sq_x1 + m) return 2;
    if (b.y() < sq_y0 - m) return 3;
    if (b.y() > sq_y1 + m) return 4;
    if (b.x() < sq_x0 || b.x() >= sq_x1 || b.y() < sq_y0 || b.y() >= sq_y1) return kMixed;
    const long i = static_cast<long>(std::floor(b.x() / s));
    const long j = static_cast<long>(std::floor(b.y() / s));
    return 5 + (j + 1) * (columns + 1) + (i + 1);
  };
  const Eigen::Vector2d corners_of_pixel[4] = {{-0.5, -0.5}, {0.5, -0.5}, {-0.5, 0.5}, {0.5, 0.5}};
  cv::Mat accum(H, W, CV_32F);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const double bg = params.background_image.empty() ? params.background
                                                        : params.background_image.at<uint8_t>(y, x);
      const long r = region(samplePosition(map, x, y, corners_of_pixel[0]));
      bool uniform = r != kMixed;
      for (int c = 1; c < 4 && uniform; ++c)
        uniform = region(samplePosition(map, x, y, corners_of_pixel[c])) == r;
      if (uniform) {
        double value = bg;
        if (r >= 5) {
          const long k = r - 5, i = k % (columns + 1) - 1, j = k / (columns + 1) - 1;
          value = ((i + j) % 2 == 0) ? params.black : params.white;
        }
        double sum = 0;
        for (size_t k = 0; k < offsets.size(); ++k) sum += value;
        accum.at<float>(y, x) = static_cast<float>(sum / offsets.size());
        continue;
      }
      double sum = 0;
      for (const Eigen::Vector2d& o : offsets) {
        const Eigen::Vector3d d = pinholeRay(camera.K, samplePosition(map, x, y, o));
        const double nd = n.dot(d);
        const double lambda = std::abs(nd) > 1e-12 ? nt / nd : -1.0;
        if (lambda <= 0) {
          sum += bg;
          continue;
        }
        const Eigen::Vector3d b = board_pose.R.transpose() * (lambda * d - board_pose.t);
        if (b.x() < sq_x0 - m || b.x() > sq_x1 + m || b.y() < sq_y0 - m || b.y() > sq_y1 + m) {
          sum += bg;
        } else if (b.x() < sq_x0 || b.x() >= sq_x1 || b.y() < sq_y0 || b.y() >= sq_y1) {
          sum += params.white;
        } else {
          const long i = static_cast<long>(std::floor(b.x() / s));
          const long j = static_cast<long>(std::floor(b.y() / s));
          sum += ((i + j) % 2 == 0) ? params.black : params.white;
        }
      }
      accum.at<float>(y, x) = static_cast<float>(sum / offsets.size());
    }
  }
  cv::Mat out;
  blurNoiseAndStore(accum, params.blur_sigma, params.noise_sigma, params.noise_seed, &out);
  return out;
}

cv::Mat makeProceduralBackground(cv::Size size, uint32_t seed) {
  // Mostly grey blotches with a mild colour cast, like an out-of-focus room, not a rainbow.
  cv::RNG rng(seed ? seed : 0x2545f491u);
  cv::Mat coarse(std::max(2, size.height / 48), std::max(2, size.width / 48), CV_32F);
  rng.fill(coarse, cv::RNG::UNIFORM, cv::Scalar(50), cv::Scalar(170));
  cv::Mat lum;
  cv::resize(coarse, lum, size, 0, 0, cv::INTER_CUBIC);
  cv::GaussianBlur(lum, lum, cv::Size(0, 0), 6.0);
  const cv::Vec3f cast(static_cast<float>(rng.uniform(0.85, 1.15)),
                       static_cast<float>(rng.uniform(0.85, 1.15)),
                       static_cast<float>(rng.uniform(0.85, 1.15)));
  const float ramp_size = static_cast<float>(rng.uniform(-40.0, 40.0));
  cv::Mat out(size, CV_32FC3);
  for (int y = 0; y < size.height; ++y) {
    const float ramp = ramp_size * (static_cast<float>(y) / std::max(1, size.height - 1) - 0.5f);
    for (int x = 0; x < size.width; ++x) {
      const float l = lum.at<float>(y, x) + ramp;
      out.at<cv::Vec3f>(y, x) = cv::Vec3f(l * cast[0], l * cast[1], l * cast[2]);
    }
  }
  cv::Mat fine(size, CV_32FC3);
  rng.fill(fine, cv::RNG::NORMAL, 0.0, 3.0);
  out += fine;
  out.convertTo(out, CV_8UC3);
  return out;
}

namespace {

// The texture's skin: base colour, low-frequency blotches (mostly brightness, a little redness,
// so the skin does not look painted), a darker rim and warmer cheeks. L: the landmarks in
// texture pixels; face_scale: the outer eye corners' distance.
cv::Mat proceduralSkin(const std::vector<cv::Point2f>& L, double face_scale, int size,
                       cv::RNG& rng) {
  auto dist = [](cv::Point2f a, cv::Point2f b) { return std::hypot(a.x - b.x, a.y - b.y); };
  const cv::Size sz(size, size);
  cv::Mat skin(sz, CV_32FC3, cv::Scalar(145, 172, 214));
  cv::Mat lum(std::max(2, size / 24), std::max(2, size / 24), CV_32F);
  cv::Mat red(lum.size(), CV_32F);
  rng.fill(lum, cv::RNG::NORMAL, 0.0, 8.0);
  rng.fill(red, cv::RNG::NORMAL, 0.0, 4.0);
  cv::resize(lum, lum, sz, 0, 0, cv::INTER_CUBIC);
  cv::resize(red, red, sz, 0, 0, cv::INTER_CUBIC);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const float l = lum.at<float>(y, x), r = red.at<float>(y, x);
      skin.at<cv::Vec3f>(y, x) += cv::Vec3f(l - r, l - r, l + r);
    }
  }
  const cv::Point2f centre = (L[30] + L[27]) * 0.5f;
  const cv::Point2f cheek_r = (L[36] + L[48]) * 0.5f + (L[36] - L[45]) * 0.12f;
  const cv::Point2f cheek_l = (L[45] + L[54]) * 0.5f + (L[45] - L[36]) * 0.12f;
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const cv::Point2f p(static_cast<float>(x), static_cast<float>(y));
      const double r = dist(p, centre) / face_scale;
      const double rim = std::min(1.0, std::max(0.0, r - 0.7));
      const double cr = std::exp(-std::pow(dist(p, cheek_r) / (0.22 * face_scale), 2)) +
                        std::exp(-std::pow(dist(p, cheek_l) / (0.22 * face_scale), 2));
      skin.at<cv::Vec3f>(y, x) +=
          cv::Vec3f(static_cast<float>(-30 * rim - 8 * cr), static_cast<float>(-30 * rim - 14 * cr),
                    static_cast<float>(-25 * rim + 6 * cr));
    }
  }
  return skin;
}

// The facial features painted onto the skin, each drawn as a soft mask and blended with its
// colour.
struct FeaturePainter {
  cv::Mat& skin;
  const std::vector<cv::Point2f>& L;
  int size;
  double px;                        // one "face percent" in texture pixels
  static constexpr int kShift = 2;  // 2 fractional bits for the drawing calls

  static float dist(cv::Point2f a, cv::Point2f b) { return std::hypot(a.x - b.x, a.y - b.y); }
  std::vector<cv::Point> range(int a, int b) const {
    std::vector<cv::Point> pts;
    for (int i = a; i <= b; ++i)
      pts.emplace_back(cv::Point(cvRound(L[i].x * 4), cvRound(L[i].y * 4)));
    return pts;
  }
  cv::Mat blank() const { return cv::Mat(cv::Size(size, size), CV_8U, cv::Scalar(0)); }
  void blend(const cv::Mat& mask8, double blur, const cv::Scalar& colour, double opacity) {
    cv::Mat mask;
    mask8.convertTo(mask, CV_32F, opacity / 255.0);
    if (blur > 0) cv::GaussianBlur(mask, mask, cv::Size(0, 0), blur);
    for (int y = 0; y < size; ++y) {
      for (int x = 0; x < size; ++x) {
        const float a = mask.at<float>(y, x);
        if (a <= 0) continue;
        cv::Vec3f& s = skin.at<cv::Vec3f>(y, x);
        for (int c = 0; c < 3; ++c) s[c] = s[c] * (1 - a) + static_cast<float>(colour[c]) * a;
      }
    }
  }

  void brows() {
    cv::Mat m = blank();
    const int thick = std::max(2, cvRound(5 * px));
    cv::polylines(m, std::vector<std::vector<cv::Point>>{range(17, 21), range(22, 26)}, false,
                  cv::Scalar(255), thick, cv::LINE_AA, kShift);
    blend(m, 1.5 * px, cv::Scalar(45, 60, 85), 0.85);
  }
  // Eye `e` (0, 1): sclera, iris, pupil, lid line.
  void eye(int e) {
    const int first = 36 + 6 * e;
    const std::vector<cv::Point> outline = range(first, first + 5);
    cv::Mat m = blank();
    cv::fillPoly(m, std::vector<std::vector<cv::Point>>{outline}, cv::Scalar(255), cv::LINE_AA,
                 kShift);
    blend(m, 0.5 * px, cv::Scalar(215, 220, 228), 1.0);
    cv::Point2f c(0, 0);
    for (int i = first; i < first + 6; ++i) c += L[i] * (1.0f / 6.0f);
    const double h = 0.5 * (dist(L[first + 1], L[first + 5]) + dist(L[first + 2], L[first + 4]));
    cv::Mat iris = blank(), clip = m.clone();
    cv::circle(iris, cv::Point(cvRound(c.x * 4), cvRound(c.y * 4)), cvRound(0.55 * h * 4),
               cv::Scalar(255), cv::FILLED, cv::LINE_AA, kShift);
    cv::min(iris, clip, iris);
    blend(iris, 0.3 * px, cv::Scalar(60, 85, 110), 1.0);
    cv::Mat pupil = blank();
    cv::circle(pupil, cv::Point(cvRound(c.x * 4), cvRound(c.y * 4)), cvRound(0.22 * h * 4),
               cv::Scalar(255), cv::FILLED, cv::LINE_AA, kShift);
    cv::min(pupil, clip, pupil);
    blend(pupil, 0.3 * px, cv::Scalar(20, 20, 25), 1.0);
    cv::Mat lid = blank();
    cv::polylines(lid, std::vector<std::vector<cv::Point>>{outline}, true, cv::Scalar(255),
                  std::max(1, cvRound(1.5 * px)), cv::LINE_AA, kShift);
    blend(lid, 0.4 * px, cv::Scalar(40, 45, 60), 0.9);
  }
  // The lips, then the mouth opening between the inner lip contour.
  void mouth() {
    cv::Mat m = blank();
    cv::fillPoly(m, std::vector<std::vector<cv::Point>>{range(48, 59)}, cv::Scalar(255),
                 cv::LINE_AA, kShift);
    blend(m, 0.8 * px, cv::Scalar(95, 95, 175), 0.9);
    cv::Mat inner = blank();
    cv::fillPoly(inner, std::vector<std::vector<cv::Point>>{range(60, 67)}, cv::Scalar(255),
                 cv::LINE_AA, kShift);
    blend(inner, 0.5 * px, cv::Scalar(40, 35, 70), 1.0);
  }
  // The nostrils under the nose between the alar base (31, 35) and the columella (33), and a
  // soft shadow line along the nose sides so the nose reads in appearance.
  void nose() {
    cv::Mat m = blank();
    for (const auto& [outer, mid] : {std::pair<int, int>{31, 32}, std::pair<int, int>{35, 34}}) {
      const cv::Point2f c = (L[outer] + L[mid] + L[33]) * (1.0f / 3.0f);
      const float w = 0.45f * static_cast<float>(dist(L[outer], L[33]));
      cv::ellipse(m, cv::RotatedRect(c, cv::Size2f(w, 0.5f * w), 0.0f), cv::Scalar(255), cv::FILLED,
                  cv::LINE_AA);
    }
    blend(m, 0.8 * px, cv::Scalar(55, 65, 100), 0.9);
    cv::Mat shadow = blank();
    cv::polylines(shadow, std::vector<std::vector<cv::Point>>{range(27, 30)}, false,
                  cv::Scalar(255), std::max(1, cvRound(3 * px)), cv::LINE_AA, kShift);
    blend(shadow, 3 * px, cv::Scalar(150, 175, 220), 0.4);
  }
};

}  // namespace

cv::Mat makeProceduralFaceTexture(const TexturedMesh& mesh,
                                  const std::vector<int>& landmark_vertices, int size,
                                  uint32_t seed) {
  const char* what = "procedural face texture";
  if (landmark_vertices.size() != 68) throw Error(what, "needs the 68 iBUG landmark vertices");
  if (size < 64) throw Error(what, "texture size must be at least 64");
  for (int id : landmark_vertices) {
    if (id < 0 || static_cast<size_t>(id) >= mesh.uv.size()) {
      throw Error(what, "landmark vertex " + std::to_string(id) + " is not in the mesh");
    }
  }
  // Landmark positions on the texture, in pixels.
  std::vector<cv::Point2f> L;
  for (int id : landmark_vertices) {
    const Eigen::Vector2d& t = mesh.uv[id];
    L.emplace_back(static_cast<float>(t.x() * size - 0.5),
                   static_cast<float>((1.0 - t.y()) * size - 0.5));
  }
  const double face_scale = FeaturePainter::dist(L[36], L[45]);  // outer eye corners
  cv::RNG rng(seed ? seed : 0x51ed270bu);
  cv::Mat skin = proceduralSkin(L, face_scale, size, rng);
  FeaturePainter paint{skin, L, size, face_scale / 100.0};
  paint.brows();
  paint.eye(0);
  paint.eye(1);
  paint.mouth();
  paint.nose();
  cv::Mat pores(skin.size(), CV_32F);
  rng.fill(pores, cv::RNG::NORMAL, 0.0, 5.0);
  cv::GaussianBlur(pores, pores, cv::Size(0, 0), 0.8);
  cv::Mat pores3;
  cv::merge(std::vector<cv::Mat>{pores, pores, pores}, pores3);
  skin += pores3;
  cv::Mat out;
  skin.convertTo(out, CV_8UC3);
  return out;
}

}  // namespace aam25d
