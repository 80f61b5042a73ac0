#pragma once
// Synthetic images with exact geometry: a textured triangle mesh or a chessboard seen by a
// calibrated camera (lens distortion included), for demos and ground-truth tests.
//
// Pixel convention as projectPoint: (0,0) is the centre of the top-left pixel. Texture lookup:
// UV (u, v) in OBJ convention lands on texture pixel (u * cols - 0.5, (1 - v) * rows - 0.5).
#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "common/camera.h"
#include "common/shape.h"
#include "datasets/obj_mesh.h"

namespace aam25d {

// The pinhole (undistorted) pixel each output pixel centre sees, and its derivative, so that
// sub-pixel samples can be placed without re-solving the distortion. Building it is the costly
// part of rendering through a distorted camera; build it once per camera for many images.
struct UndistortionMap {
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector2d> pinhole;   // row-major, width * height
  std::vector<Eigen::Matrix2d> jacobian;  // d pinhole / d pixel
  bool identity = true;                   // camera without distortion: pinhole == pixel
};
UndistortionMap makeUndistortionMap(const Camera& camera);

struct MeshRenderParams {
  int supersample = 2;           // samples per pixel along each axis (anti-aliasing)
  bool cull_back_faces = false;  // needs outward-wound triangles; the z-buffer is enough
  double shading = 0.0;          // 0: texture only; 1: full Lambert from a light at the camera
  cv::Scalar background = cv::Scalar(90, 90, 90);  // BGR, used when background_image is empty
  cv::Mat background_image;                        // CV_8UC3, camera size; optional
  double blur_sigma = 0.0;                         // lens blur (Gaussian PSF sigma), pixels
  double noise_sigma = 0.0;                        // Gaussian pixel noise, grey levels
  uint32_t noise_seed = 0;
  const UndistortionMap* undistortion = nullptr;  // optional, must match the camera
};

// Renders `mesh` (its triangles and UVs) with vertex positions `vertices` (3 x v, mesh frame,
// mm) placed by `pose` (camera from mesh) into `camera`: z-buffered, perspective-correct UVs,
// bilinear lookup in `texture` (CV_8UC3). Returns CV_8UC3 of the camera's size. `depth`, when
// given, receives CV_64F camera-frame z of the nearest surface at each pixel centre (infinity
// where there is none), for visibility tests.
cv::Mat renderTexturedMesh(const Camera& camera, const RigidTransform& pose,
                           const TexturedMesh& mesh, const Points3& vertices,
                           const cv::Mat& texture, const MeshRenderParams& params = {},
                           cv::Mat* depth = nullptr);

struct ChessboardRenderParams {
  int supersample = 4;          // samples per pixel along each axis
  double margin_squares = 1.0;  // white border around the squares, in squares
  double black = 25.0;          // grey levels
  double white = 230.0;
  double background = 100.0;  // used when background_image is empty
  cv::Mat background_image;   // CV_8UC1, camera size; optional
  // Lens blur (Gaussian PSF sigma, pixels). Real images have some; corner refiners such as
  // cv::cornerSubPix are several times more accurate on it than on one-pixel-sharp edges.
  double blur_sigma = 0.8;
  double noise_sigma = 0.0;  // Gaussian pixel noise, grey levels
  uint32_t noise_seed = 0;
  const UndistortionMap* undistortion = nullptr;
};

// A planar chessboard with inner_corners.width x inner_corners.height inner corners. Board frame:
// inner corner (row r, column c) at (c * square_mm, r * square_mm, 0); the square touching corner
// (0,0) from the -x,-y side is black. `board_pose` maps the board frame to the camera frame.
// Both sides show the pattern. Returns CV_8UC1 of the camera's size.
cv::Mat renderChessboard(const Camera& camera, const RigidTransform& board_pose,
                         cv::Size inner_corners, double square_mm,
                         const ChessboardRenderParams& params = {});

// Inner corners in the board frame, row-major (index r * width + c), as calibration expects.
std::vector<Eigen::Vector3d> chessboardCornerPoints(cv::Size inner_corners, double square_mm);

// Exact pixel positions (distortion included) of the inner corners, same order.
std::vector<Eigen::Vector2d> chessboardCornerPixels(const Camera& camera,
                                                    const RigidTransform& board_pose,
                                                    cv::Size inner_corners, double square_mm);

// A skin-coloured face texture in UV space (CV_8UC3, size x size): brows, eyes, lips, mouth and
// nostrils drawn where the landmark vertices' UVs put them, with soft gradients and noise so the
// appearance has texture. `landmark_vertices` are the iBUG 68 vertices of `mesh`.
cv::Mat makeProceduralFaceTexture(const TexturedMesh& mesh,
                                  const std::vector<int>& landmark_vertices, int size = 512,
                                  uint32_t seed = 1);

// A smooth random background (CV_8UC3): blurred colour noise plus a gradient.
cv::Mat makeProceduralBackground(cv::Size size, uint32_t seed);

}  // namespace aam25d
