#include "fitter/size_mode.h"

#include <cmath>

#include "common/error.h"
#include "common/pdm.h"

namespace aam25d {
namespace {

Points3 centred(const Points3& s) { return s.colwise() - s.rowwise().mean(); }

double centroidSize(const Points3& s) {
  return std::sqrt(centred(s).colwise().squaredNorm().mean());
}

}  // namespace

Model withSizeMode(const Model& model, double size_sd) {
  if (model.is2d()) throw Error("a 2D AAM has no metric size");
  if (!(size_sd > 0)) throw Error("the size mode's standard deviation must be positive");
  const ShapeModel& pdm = model.pdm;
  const Points3 s0 = shapeInstance(pdm, Eigen::VectorXd());
  const Points3 c = centred(s0);
  // The PDM's vector layout (X1..Xv, Y1..Yv, Z1..Zv).
  const int v = pdm.vertexCount();
  Eigen::VectorXd direction(3 * v);
  for (int a = 0; a < 3; ++a) direction.segment(a * v, v) = c.row(a).transpose();
  // Growing the mean by a factor (1 + e) moves it by e |c| along c / |c|.
  const double size_norm = direction.norm();
  direction -= pdm.phi * (pdm.phi.transpose() * direction);
  if (direction.norm() < 1e-6 * size_norm)
    throw Error("the shape model's modes already span its size");
  Model out = model;
  const int n = pdm.modeCount();
  out.pdm.phi.conservativeResize(Eigen::NoChange, n + 1);
  out.pdm.phi.col(n) = direction.normalized();
  out.pdm.variances.conservativeResize(n + 1);
  out.pdm.variances[n] = std::pow(size_sd * size_norm, 2);
  return out;
}

double sizeRatio(const ShapeModel& pdm, const Eigen::VectorXd& p) {
  return centroidSize(shapeInstance(pdm, p)) / centroidSize(shapeInstance(pdm, Eigen::VectorXd()));
}

}  // namespace aam25d
