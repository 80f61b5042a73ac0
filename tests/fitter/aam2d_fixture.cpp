#include "aam2d_fixture.h"

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/model_file.h"
#include "datasets/model_render.h"
#include "fit_fixture.h"
#include "fitter/internal/shape2d.h"
#include "test_data.h"

namespace aam25d::test {

namespace fs = std::filesystem;

const Model& model2d() {
  static const Model model = [] {
    const std::string dir = fs::path(fitFixtureModelPath()).parent_path().string();
    const std::string path = dir + "/face2d.aam25d";
    buildOnce(path, [&] {
      std::string out;
      if (runCommand("'" + toolPath("aam25d-build") + "' --2d '" + dir + "/cap/faces/cam1' -o '" +
                         path + "'",
                     &out) != 0)
        throw Error("building the 2D fixture model failed:\n" + out);
    });
    return loadModel(path);
  }();
  return model;
}

const Model& model2d3d() {
  static const Model model = [] {
    Model m = model2d();
    m.shape3d = fitFixtureModel().pdm;
    m.shape3d_source = "metric";
    return m;
  }();
  return model;
}

cv::Mat render2d(const Model& model, const Eigen::Vector4d& q, const Eigen::VectorXd& p,
                 const Eigen::VectorXd& lambda, const cv::Mat& background) {
  const cv::Mat texture = modelTexture(model, lambda);
  const std::vector<Eigen::Vector2d> image_vertices = shapeInstance2d(model.pdm2d, p, q);
  const std::vector<Eigen::Vector2d>& frame_vertices = model.base_mesh.vertices;
  cv::Mat out = background.clone();
  for (const Eigen::Vector3i& t : model.triangles) {
    cv::Point2f src[3], dst[3];
    cv::Point poly[3];
    for (int j = 0; j < 3; ++j) {
      src[j] = cv::Point2f(frame_vertices[t[j]].x(), frame_vertices[t[j]].y());
      dst[j] = cv::Point2f(image_vertices[t[j]].x(), image_vertices[t[j]].y());
      poly[j] = cv::Point(static_cast<int>(std::lround(dst[j].x * 16)),
                          static_cast<int>(std::lround(dst[j].y * 16)));
    }
    cv::Mat warped;
    cv::warpAffine(texture, warped, cv::getAffineTransform(src, dst), out.size(), cv::INTER_LINEAR,
                   cv::BORDER_REPLICATE);
    cv::Mat mask(out.size(), CV_8U, cv::Scalar(0));
    cv::fillConvexPoly(mask, poly, 3, cv::Scalar(255), cv::LINE_8, 4);
    warped.copyTo(out, mask);
  }
  return out;
}

InitialEstimate perturbedStart2d(const Model& model, const Eigen::Vector4d& q,
                                 const Eigen::VectorXd& p, std::mt19937& rng,
                                 std::normal_distribution<double>& g) {
  InitialEstimate start;
  start.p = p;
  for (int i = 0; i < p.size(); ++i) start.p[i] += std::sqrt(model.pdm2d.variances[i]) * g(rng);
  const Similarity2d Nt = similarityOf(model.pdm2d, q);
  const double ds = 1 + 0.03 * g(rng), da = 3 * g(rng) * M_PI / 180;
  Eigen::Matrix2d E;
  E << ds * std::cos(da), -ds * std::sin(da), ds * std::sin(da), ds * std::cos(da);
  Similarity2d Ns;
  Ns.A = E * Nt.A;
  Ns.t = Nt.t + Eigen::Vector2d(2 * g(rng), 2 * g(rng));
  start.similarity = similarityParameters(model.pdm2d, Ns);
  return start;
}

Eigen::Vector4d centredSimilarity(const Model& model, double scale, double angle_deg,
                                  Eigen::Vector2d shift) {
  Similarity2d N;
  const double a = angle_deg * M_PI / 180;
  N.A << scale * std::cos(a), -scale * std::sin(a), scale * std::sin(a), scale * std::cos(a);
  N.t = Eigen::Vector2d(0.5 * model.camera.width, 0.5 * model.camera.height) + shift;
  return similarityParameters(model.pdm2d, N);
}

}  // namespace aam25d::test
