#pragma once
// The scaled-orthographic (weak-perspective) camera of the combined 2D+3D AAM (Xiao, Baker,
// Matthews and Kanade, "Real-time combined 2D+3D active appearance models", CVPR 2004;
// Matthews, Xiao and Baker, "2D vs. 3D deformable face models", IJCV 2007): a 3D point X maps
// to scale * (the first two rows of R) X + t. Non-rigid structure from motion recovers its
// shapes under this camera (builder/nrsfm.h), and the 2D+3D fit constrains the 2D shape to be
// such a projection (fitter/internal/constraint_2d3d.h).
#include <Eigen/Core>
#include <vector>

#include "common/shape.h"

namespace aam25d {

struct ScaledOrthographic {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // object -> camera axes
  double scale = 1;                                 // image units per object unit
  Eigen::Vector2d t = Eigen::Vector2d::Zero();      // image position of the object origin

  Eigen::Matrix<double, 2, 3> rows() const { return scale * R.topRows<2>(); }
  Eigen::Vector2d project(const Eigen::Vector3d& X) const { return rows() * X + t; }
  std::vector<Eigen::Vector2d> project(const Points3& X) const;
};

// The scaled-orthographic camera nearest to the affine one x = M X + t: M's two rows replaced
// by the nearest pair of orthogonal rows of equal length (their singular values' mean), R
// completed to a right-handed rotation by the rows' cross product.
ScaledOrthographic nearestScaledOrthographic(const Eigen::Matrix<double, 2, 3>& M,
                                             const Eigen::Vector2d& t);

// The camera that best maps the rigid points X (one column per point) to `image` in the least
// squares sense: the affine solution made scaled-orthographic, then refined by Gauss-Newton on
// (rotation, scale, t). The depth-flip ambiguity of orthography is left to the caller: the
// mirror solution (R reflected in the image plane) fits equally well.
ScaledOrthographic fitScaledOrthographic(const Points3& X,
                                         const std::vector<Eigen::Vector2d>& image);

}  // namespace aam25d
