#pragma once
// What a model file holds: a description of the face, never any fit state.
#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/features.h"
#include "common/record_file.h"

namespace aam25d {

// The metric 3D point distribution model, s = s0 + Phi p (paper eq. 1 without pose terms).
struct ShapeModel {
  Eigen::VectorXd s0;         // mean shape (X1..Xv, Y1..Yv, Z1..Zv), mm, in the PDM frame
  Eigen::MatrixXd phi;        // 3v x n orthonormal modes
  Eigen::VectorXd variances;  // n mode variances, mm^2
  int vertexCount() const { return static_cast<int>(s0.size() / 3); }
  int modeCount() const { return static_cast<int>(phi.cols()); }
};

// The standard 2D AAM's shape model (Matthews and Baker, "Active appearance models revisited",
// 2004), the baseline the paper compares against: s = N(s0 + Phi p; q) in image pixels, with
// N the 2D similarity whose parameters q act through the orthonormal basis `similarity`:
// N(s0; q) = s0 + similarity * q. Units are pixels of the aligned training shapes.
struct ShapeModel2D {
  Eigen::VectorXd s0;          // mean shape (x1..xv, y1..yv), centred at the origin
  Eigen::MatrixXd similarity;  // 2v x 4: s0, s0 rotated by 90 degrees, x and y shifts, normalised
  Eigen::MatrixXd phi;         // 2v x n orthonormal modes, orthogonal to `similarity`
  Eigen::VectorXd variances;   // n mode variances, px^2
  int vertexCount() const { return static_cast<int>(s0.size() / 2); }
  int modeCount() const { return static_cast<int>(phi.cols()); }
  bool empty() const { return s0.size() == 0; }
};

// The projected base mesh s0p rasterised at the model's texture resolution (paper eq. 9): the
// frame in which appearance images live. Pixels and barycentric coordinates are derived from
// the vertices and triangles (common/texture_frame.h); the file stores what a reader without
// this code needs (size, vertices, pixel list).
struct BaseMeshGeometry {
  int width = 0, height = 0;                         // texture frame size, pixels
  std::vector<Eigen::Vector2d> vertices;             // s0p in texture-frame pixels
  double scale = 0;                                  // texture-frame pixels per camera pixel of s0p
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();  // frame = scale * camera_pixel + offset
  // Width (frame pixels) of the band outside the mesh outline that the frame also holds (format
  // 1.9; 0 before: common/texture_frame.h).
  double band = 0;
  std::vector<Eigen::Vector2i> pixels;  // (x, y) of every pixel inside the mesh or its band
  bool empty() const { return pixels.empty(); }
};

// The appearance model A(x) = A0 + sum lambda_i A_i (eq. 10) over the base mesh pixels, in the
// units of the model's feature type (Model::features: grey levels in [0, 255] for grey), C
// channels laid out channel-major (common/features.h): every vector below has C x pixels
// entries ("samples"); plus the gain and offset images A_{m+1} = A0 and A_{m+2} = 1
// orthonormalised against the modes (section 2.3), one pair for the whole vector: the feature
// types other than grey are normalised already, and a pair per channel would add 2 (C - 1)
// parameters that the illumination does not call for.
struct AppearanceModel {
  Eigen::VectorXd mean;         // A0, one value per sample
  Eigen::MatrixXd modes;        // samples x m, orthonormal eigen-images A_i
  Eigen::VectorXd variances;    // m eigenvalues (feature units^2)
  Eigen::MatrixXd gain_offset;  // samples x 2: orthonormalised A0 and 1, orthogonal to `modes`
  // Per sample, the robust fitters' Talwar threshold (eq. 32), feature units, estimated from the
  // residuals of fits to the training images (MAD); empty when not estimated.
  Eigen::VectorXd robust_scale;
  double variance_kept = 0;  // fraction of the training texture variance the modes keep
  int training_textures = 0;
  int modeCount() const { return static_cast<int>(modes.cols()); }
  bool empty() const { return mean.size() == 0; }
};

// A coarser level of the coarse-to-fine fit (format 1.5): the shape model's first
// `shape_modes` modes and a smaller texture frame with its own appearance model, learned from
// training images smoothed by a Gaussian of `image_blur` camera pixels, as the fitter smooths
// the image it fits at this level (common/model_levels.h).
// A contour landmark's path across the cheek (format 1.11; common/contour_slide.h): the ellipse
// x(phi) = centre + lateral cos(phi) outward + depth sin(phi) forward in the PDM frame, which
// approximates the face's horizontal cross-section through the landmark. The landmark marks
// where the line of sight grazes that section, so it sits at the angle phi where the ellipse's
// normal is perpendicular to the ray from the camera centre; at `base_angle` (the training
// shapes' convention: the silhouette seen from the base pose) it is the PDM's own vertex.
struct ContourCurve {
  int vertex = -1;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d outward = Eigen::Vector3d::UnitX();  // unit, away from the face's midline
  Eigen::Vector3d forward = Eigen::Vector3d::UnitZ();  // unit, toward the face's front
  double lateral = 0, depth = 0;                       // semi-axes (mm)
  double base_angle = 0;                               // radians
};

struct CoarseLevel {
  int shape_modes = 0;
  double image_blur = 0;  // Gaussian sigma, camera pixels
  BaseMeshGeometry base_mesh;
  AppearanceModel appearance;
};

// A new member is copied by untexturedCopy (common/model_levels.cpp) too, unless it is a texture.
struct Model {
  std::string format_version;  // as read from the file ("1.1"); saving writes the current
  std::string tool_version;
  std::string created;          // ISO 8601, UTC
  std::string landmark_scheme;  // e.g. "ibug68"
  int landmark_count = 0;
  int training_shapes = 0;
  double shape_variance_kept = 0;  // fraction of the training variance the modes keep
  Camera camera;                   // the camera the model projects into (eq. 8)
  RigidTransform base_pose;        // R0, t0: PDM frame -> camera frame
  ShapeModel pdm;                  // the 2.5D model's metric 3D PDM (empty in a 2D model)
  ShapeModel2D pdm2d;  // a 2D AAM's shape model (empty in a 2.5D model); camera and base_pose
                       // are then unused but for the image size the model was trained on
  // A 2D model's 3D shape model for the combined 2D+3D fit (format 1.8; Matthews, Xiao and
  // Baker 2007): 3D shapes up to scale, which a scaled-orthographic camera projects onto the 2D
  // shape (fitter/internal/constraint_2d3d.h). Empty otherwise.
  ShapeModel shape3d;
  // Where shape3d came from: "em-ppca" (non-rigid structure from motion of the training shapes,
  // builder/nrsfm.h) or "metric" (a 2.5D model's metric PDM); empty without shape3d.
  std::string shape3d_source;
  std::vector<Eigen::Vector3i> triangles;  // Delaunay of the projected mean shape s0p
  BaseMeshGeometry base_mesh;              // empty in a shape-only model
  // What the appearance models of every level describe (format 1.7; grey before).
  FeatureType features = FeatureType::kGrey;
  AppearanceModel appearance;  // empty in a shape-only model
  // The coarse-to-fine fit's levels below the finest (base_mesh, appearance), coarsest first;
  // empty in a one-level model (all models of format 1.4 and older).
  std::vector<CoarseLevel> coarse_levels;
  // Per face detector ("haar", "dlib"; common/face_detector.h), where the landmarks lie
  // relative to its box (fitter/initial_estimate.h), measured on the training images:
  // (dx, dy, width) in box widths; a detector is absent when not measured.
  std::map<std::string, Eigen::VectorXd> box_relations;
  // The MAP fit's default prior weight (fitter/internal/parameter_prior.h), chosen at build time by
  // fitting held-out training persons; unset in models of format 1.3 and older.
  std::optional<double> prior_weight;
  // The dlib anchors' default deviation (fitter/internal/landmark_anchors.h), a share of dlib's
  // outer-eye-corner distance, for a model trained on photographs (aam25d-build --photos),
  // where dlib places points the appearance cannot; unset (every other model): no anchors.
  std::optional<double> anchor_sd;
  // The contour landmarks' paths across the cheeks (ContourCurve; format 1.11): a fit slides
  // each contour vertex along its curve to the silhouette of the current pose. Written by
  // aam25d-build --contour-slide on; empty otherwise (the default build, a 2D model, a scheme
  // without a contour, older files): the contour vertices are fixed points like every other.
  std::vector<ContourCurve> contour_curves;
  // Records this version does not interpret (written by a newer minor version); kept so that
  // re-saving a model does not lose them.
  std::map<std::string, Record> extra_records;

  bool is2d() const { return !pdm2d.empty(); }
  bool has3dShapeFor2d() const { return shape3d.s0.size() != 0; }
  int vertexCount() const { return is2d() ? pdm2d.vertexCount() : pdm.vertexCount(); }
  int shapeModeCount() const { return is2d() ? pdm2d.modeCount() : pdm.modeCount(); }
  int channelCount() const { return featureChannels(features); }
};

}  // namespace aam25d
