#pragma once
// A known linear 3D shape model over MediaPipe's canonical face, for synthetic captures with exact
// ground truth, and the 68 mesh vertices that play the iBUG 68 landmarks.
#include <Eigen/Core>
#include <random>
#include <string>
#include <vector>

#include "datasets/obj_mesh.h"

namespace aam25d {

// Vertex count of MediaPipe's canonical face mesh, which ibug68LandmarkVertices() indexes.
constexpr int kCanonicalFaceVertices = 468;

// Reads the canonical face OBJ (centimetres; y up, z towards the viewer) into the face frame used
// by the synthetic data: millimetres, OpenCV axes (x towards the image right of a frontal view,
// y down, z away from the viewer), i.e. a 180 degree turn about x. A face at identity rotation in
// front of a camera looks at it. Throws Error if the file is not a 468-vertex mesh.
TexturedMesh loadCanonicalFaceMesh(const std::string& path);

// The 68 canonical-mesh vertices at the iBUG 68-point positions, in iBUG order: jaw 0-16 (the
// mesh's outer boundary, from the face's right ear (image left) under the chin to its left),
// brows 17-26, nose 27-35, eyes 36-47, mouth 48-67.
std::vector<int> ibug68LandmarkVertices();

// s = mean + modes * b, b_j ~ N(0, stddev_j^2).
struct SyntheticFaceModel {
  Eigen::VectorXd mean;    // 3v shape vector (X1..Xv, Y1..Yv, Z1..Zv), mm, face frame
  Eigen::MatrixXd modes;   // 3v x k, orthonormal columns
  Eigen::VectorXd stddev;  // k, in units of the (unit-norm) modes, i.e. mm of shape-vector norm
  int numModes() const { return static_cast<int>(modes.cols()); }
};

// Builds k smooth, plausible deformations of `mesh` (in the face frame of loadCanonicalFaceMesh):
// face width, face height, mouth opening, chin length and nose depth, then random smooth bumps
// for k > 5; the seed jitters their centres, widths and sizes. Each mode is made orthogonal to
// the rigid motions of the mean (so a sampled face keeps the mean's centroid and orientation to
// first order, and head pose stays unambiguous) and to the other modes. stddev_j is set so that
// one standard deviation moves the most-moved vertex by 4-8 mm: at the landmarks the modes are
// then about as strong as those of the PDM built from the real UTwente captures (mode std devs
// of 14-25 mm over 68 landmarks), so that recovering them is a meaningful test. Deterministic in
// (mesh, seed, num_modes). Throws Error unless the mesh has kCanonicalFaceVertices vertices.
SyntheticFaceModel makeSyntheticFaceModel(const TexturedMesh& mesh, unsigned seed,
                                          int num_modes = 4);

// Draws b ~ N(0, diag(stddev^2)), clamped to +-3 stddev, and returns mean + modes * b; b goes to
// *params when given.
Eigen::VectorXd sampleSyntheticFace(const SyntheticFaceModel& model, std::mt19937& rng,
                                    Eigen::VectorXd* params = nullptr);

// mean + modes * params.
Eigen::VectorXd synthesizeFace(const SyntheticFaceModel& model, const Eigen::VectorXd& params);

}  // namespace aam25d
