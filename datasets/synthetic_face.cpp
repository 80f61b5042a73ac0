#include "datasets/synthetic_face.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace aam25d {
namespace {

void requireCanonical(const TexturedMesh& mesh, const std::string& where) {
  if (mesh.vertices.cols() != kCanonicalFaceVertices) {
    throw Error(where, "the mesh has " + std::to_string(mesh.vertices.cols()) +
                           " vertices; the synthetic face needs MediaPipe's " +
                           std::to_string(kCanonicalFaceVertices) + "-vertex canonical face");
  }
}

double smoothstep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// iBUG landmark numbers of the features the deformations are anchored to.
constexpr int kNoseTip = 30;
constexpr int kUpperInnerLip = 62;
constexpr int kLowerInnerLip = 66;

}  // namespace

TexturedMesh loadCanonicalFaceMesh(const std::string& path) {
  TexturedMesh mesh = readObj(path, 10.0);
  requireCanonical(mesh, path);
  // 180 degrees about x: (x, y, z) -> (x, -y, -z), a rotation, so triangle winding stays outward.
  mesh.vertices.row(1) *= -1.0;
  mesh.vertices.row(2) *= -1.0;
  return mesh;
}

std::vector<int> ibug68LandmarkVertices() {
  // Chosen from the canonical mesh's geometry (frontal projection): the jaw is its outer boundary
  // loop resampled by arc length from eye-corner height to the chin; brows follow the upper brow
  // edge; eye corners and lids come from the eyelid vertex ring at 1/3 and 2/3 of the eye width;
  // lips from the outer and inner lip rings. Left-side points mirror the right-side ones.
  return {127, 234, 93,  132, 58,  136, 150, 176, 152, 400, 379, 365, 288, 361,  // jaw 0-13
          323, 454, 356,                                                         // jaw 14-16
          70,  63,  105, 66,  107, 336, 296, 334, 293, 300,                      // brows 17-26
          168, 197, 195, 4,   98,  99,  2,   328, 327,                           // nose 27-35
          33,  160, 158, 133, 153, 144,                                          // right eye
          362, 385, 387, 263, 373, 380,                                          // left eye
          61,  39,  37,  0,   267, 269, 291, 405, 314, 17,  84,  181,            // outer lip
          78,  81,  13,  311, 308, 402, 14,  178};                               // inner lip
}

SyntheticFaceModel makeSyntheticFaceModel(const TexturedMesh& mesh, unsigned seed, int num_modes) {
  requireCanonical(mesh, "synthetic face model");
  if (num_modes < 1) throw Error("synthetic face model", "needs at least one mode");
  const Points3& P = mesh.vertices;
  const int v = static_cast<int>(P.cols());
  const Eigen::Vector3d centroid = P.rowwise().mean();
  const std::vector<int> lm = ibug68LandmarkVertices();
  const Eigen::Vector3d nose = P.col(lm[kNoseTip]);
  const double mouth_y = 0.5 * (P(1, lm[kUpperInnerLip]) + P(1, lm[kLowerInnerLip]));

  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  auto vary = [&](double value, double fraction) { return value * (1.0 + fraction * jitter(rng)); };

  // Each candidate: a displacement field (3 x v) and the displacement, in mm, of its most-moved
  // vertex at one standard deviation.
  std::vector<Points3> fields;
  std::vector<double> max_mm;
  auto add = [&](Points3 field, double mm) {
    fields.push_back(std::move(field));
    max_mm.push_back(mm);
  };
  {  // face width
    Points3 d = Points3::Zero(3, v);
    d.row(0) = P.row(0).array() - centroid.x();
    add(d, vary(5.0, 0.2));
  }
  {  // face height
    Points3 d = Points3::Zero(3, v);
    d.row(1) = P.row(1).array() - centroid.y();
    add(d, vary(5.0, 0.2));
  }
  {  // mouth opening: lower lip and jaw drop, fading towards the cheeks
    const double width = vary(35.0, 0.2);
    Points3 d = Points3::Zero(3, v);
    for (int i = 0; i < v; ++i) {
      const double below = 1.0 / (1.0 + std::exp(-(P(1, i) - mouth_y) / 1.5));
      d(1, i) = below * std::exp(-P(0, i) * P(0, i) / (2 * width * width));
    }
    add(d, vary(6.0, 0.2));
  }
  {  // chin length: the face below the mouth stretches downwards
    const double y0 = mouth_y + 3.0 * jitter(rng);
    Points3 d = Points3::Zero(3, v);
    for (int i = 0; i < v; ++i) {
      d(1, i) = smoothstep(y0 - 8.0, y0 + 8.0, P(1, i)) * std::max(0.0, P(1, i) - y0 + 8.0);
    }
    add(d, vary(5.0, 0.2));
  }
  {  // nose depth: a bump around the tip, towards the viewer (-z)
    const double sigma = vary(16.0, 0.2);
    const Eigen::Vector2d c(nose.x() + 1.0 * jitter(rng), nose.y() + 2.0 * jitter(rng));
    Points3 d = Points3::Zero(3, v);
    for (int i = 0; i < v; ++i) {
      const double r2 = (P.col(i).head<2>() - c).squaredNorm();
      d(2, i) = -std::exp(-r2 / (2 * sigma * sigma));
    }
    add(d, vary(4.0, 0.2));
  }
  std::uniform_int_distribution<int> pick_vertex(0, v - 1);
  while (static_cast<int>(fields.size()) < num_modes) {  // random smooth bumps
    const Eigen::Vector3d c = P.col(pick_vertex(rng));
    const double sigma = vary(25.0, 0.3);
    Eigen::Vector3d dir(0.3 * jitter(rng), 0.3 * jitter(rng), jitter(rng) > 0 ? 1.0 : -1.0);
    dir.normalize();
    Points3 d(3, v);
    for (int i = 0; i < v; ++i) {
      d.col(i) = dir * std::exp(-(P.col(i) - c).squaredNorm() / (2 * sigma * sigma));
    }
    add(d, vary(3.0, 0.2));
  }

  // Rigid motions of the mean (3 translations, 3 infinitesimal rotations) come first, so QR
  // removes them from every mode, then each mode from the ones after it.
  const int k = num_modes;
  Eigen::MatrixXd A(3 * v, 6 + k);
  for (int a = 0; a < 3; ++a) {
    Points3 d = Points3::Zero(3, v);
    d.row(a).setOnes();
    A.col(a) = pointsToShape(d);
    Points3 r(3, v);
    for (int i = 0; i < v; ++i) {
      r.col(i) = Eigen::Vector3d::Unit(a).cross(P.col(i) - centroid);
    }
    A.col(3 + a) = pointsToShape(r);
  }
  for (int j = 0; j < k; ++j) A.col(6 + j) = pointsToShape(fields[j]);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(3 * v, 6 + k);

  SyntheticFaceModel model;
  model.mean = pointsToShape(P);
  model.modes.resize(3 * v, k);
  model.stddev.resize(k);
  for (int j = 0; j < k; ++j) {
    Eigen::VectorXd mode = Q.col(6 + j);
    if (mode.dot(A.col(6 + j)) < 0) mode = -mode;  // keep the named direction's sign
    model.modes.col(j) = mode;
    const Points3 m = shapeToPoints(mode);
    model.stddev[j] = max_mm[j] / m.colwise().norm().maxCoeff();
  }
  return model;
}

Eigen::VectorXd sampleSyntheticFace(const SyntheticFaceModel& model, std::mt19937& rng,
                                    Eigen::VectorXd* params) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd b(model.numModes());
  for (int j = 0; j < b.size(); ++j) {
    b[j] = std::clamp(normal(rng), -3.0, 3.0) * model.stddev[j];
  }
  if (params) *params = b;
  return synthesizeFace(model, b);
}

Eigen::VectorXd synthesizeFace(const SyntheticFaceModel& model, const Eigen::VectorXd& params) {
  if (params.size() != model.numModes()) {
    throw Error("synthetic face model", "expected " + std::to_string(model.numModes()) +
                                            " shape parameters, got " +
                                            std::to_string(params.size()));
  }
  return model.mean + model.modes * params;
}

}  // namespace aam25d
