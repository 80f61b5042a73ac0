#pragma once
// Non-rigid structure from motion by EM of probabilistic PCA (Torresani, Hertzmann and Bregler,
// "Nonrigid structure-from-motion: estimating shape and motion with hierarchical priors", PAMI
// 2008): many 2D shapes of a deforming face seen by scaled-orthographic cameras give a linear 3D
// shape basis, the affine 3D model of the combined 2D+3D AAM (Xiao, Baker, Matthews and Kanade,
// CVPR 2004; Matthews, Xiao and Baker, IJCV 2007).
//
// Model per frame f (2D shapes centred, so translation drops out):
//   x_f = G_f (S-bar + sum_k z_fk V_k) + noise,  z_f ~ N(0, I),  noise iid N(0, sigma^2),
// with G_f = c_f times the first two rows of a rotation. Treating z_f as hidden (rather than a
// free per-frame parameter) is what keeps the deformation from absorbing depth errors and noise.
#include <Eigen/Core>
#include <vector>

#include "common/model.h"
#include "common/scaled_orthographic.h"
#include "common/shape.h"

namespace aam25d {

struct NrsfmOptions {
  int modes = 3;  // K deformation modes besides the mean
  int max_iterations = 200;
  // Relative change of the negative log-likelihood (z marginalised, which EM never increases)
  // that stops EM. EM creeps along deformations that mimic a rotation of the mean (the cameras
  // can absorb them), so 1e-7 may take thousands of iterations; 200 come close in practice.
  double tolerance = 1e-7;
};

struct NrsfmResult {
  Points3 mean;                               // 3 x v mean shape S-bar (object frame, centred)
  std::vector<Points3> modes;                 // K shapes V_k, 3 x v each
  std::vector<ScaledOrthographic> cameras;    // per frame, t = the frame's 2D centroid
  std::vector<Eigen::VectorXd> coefficients;  // per frame posterior mean z_f (K)
  std::vector<Points3> shapes;  // per frame reconstruction S-bar + sum z_fk V_k (3 x v)
  double noise_sd = 0;          // sigma of the 2D noise (per coordinate), input units
  double rms = 0;  // 2D reprojection RMS (point distance) of the posterior means, input units
  int iterations = 0;
};

// Recovers the basis, cameras and coefficients from `frames` (one 2D shape per frame, the same
// points in the same order). Orthography leaves a global rotation, a depth flip (mirror z) and a
// scale shared by the cameras and the shapes undetermined; the result is one consistent choice.
// Throws aam25d::Error when there are too few frames (fewer than max(2K + 2, 6)), frames of
// different point counts, fewer than 6 points, or non-finite input.
// The fewest frames that determine K modes: max(2K + 2, 6).
int nrsfmMinimumFrames(int modes);

NrsfmResult nrsfmEmPpca(const std::vector<std::vector<Eigen::Vector2d>>& frames,
                        const NrsfmOptions& options = {});

// The affine 3D PDM the 2D+3D AAM fits: the reconstructed shapes aligned by generalised
// Procrustes (builder/gpa.h, scale removed) and their PCA (builder/shape_pca.h) keeping
// `variance_kept` of the variance (at most `max_modes` modes, 0 = no limit). The units are those
// of the GPA mean (arbitrary: orthography recovers shape up to scale). s0 is stacked
// (X1..Xv, Y1..Yv, Z1..Zv) as common/shape.h's shapeToPoints expects; phi is 3v x n orthonormal.
ShapeModel affineShapeModel(const NrsfmResult& r, double variance_kept = 0.98, int max_modes = 0);

}  // namespace aam25d
