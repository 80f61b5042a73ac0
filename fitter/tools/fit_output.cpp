#include "fitter/tools/fit_output.h"

#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <utility>

#include "common/atomic_file.h"
#include "common/eigen_json.h"
#include "common/error.h"

namespace aam25d {

using Json = nlohmann::json;

namespace {

constexpr int kShift = 4;  // sub-pixel bits of the drawing calls
constexpr double kOne = 1 << kShift;

cv::Point fixedPoint(double x, double y) {
  return {static_cast<int>(std::lround(x * kOne)), static_cast<int>(std::lround(y * kOne))};
}

cv::Mat toBgr8(const cv::Mat& image) {
  cv::Mat out = image;
  if (out.depth() != CV_8U) {
    double lo = 0, hi = 0;
    cv::minMaxLoc(out.reshape(1), &lo, &hi);
    out.convertTo(out, CV_8U, hi <= 1.0 ? 255.0 : 1.0);
  }
  if (out.channels() == 1)
    cv::cvtColor(out, out, cv::COLOR_GRAY2BGR);
  else if (out.channels() == 4)
    cv::cvtColor(out, out, cv::COLOR_BGRA2BGR);
  return out.clone();
}

cv::Scalar statusColour(FitStatus s) {
  switch (s) {
    case FitStatus::kConverged:
      return {80, 220, 80};
    case FitStatus::kIterationLimit:
      return {60, 200, 230};
    default:
      return {70, 70, 235};
  }
}

// Unique undirected edges of the triangles.
std::vector<std::pair<int, int>> meshEdges(const std::vector<Eigen::Vector3i>& triangles) {
  std::set<std::pair<int, int>> edges;
  for (const Eigen::Vector3i& t : triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  return {edges.begin(), edges.end()};
}

// One orthographic view of the 3D mesh: panel axes (u right, v down) and the direction towards
// the viewer, all in the camera frame.
struct View {
  const char* name;
  Eigen::Vector3d u, v, towards_viewer;
};

void drawMeshView(cv::Mat& panel, const View& view, const Eigen::Matrix3Xd& shape,
                  const std::vector<Eigen::Vector3i>& triangles, double mm_to_px,
                  const Eigen::Vector3d& centre, const cv::Scalar& colour) {
  const double half = 0.5 * panel.cols;
  auto at = [&](int k) {
    const Eigen::Vector3d d = shape.col(k) - centre;
    return Eigen::Vector2d(half + mm_to_px * view.u.dot(d), half + mm_to_px * view.v.dot(d));
  };
  // Painter's algorithm: far triangles first, Lambert shading by the facing of each triangle.
  std::vector<std::pair<double, int>> order;
  for (size_t i = 0; i < triangles.size(); ++i) {
    const Eigen::Vector3i& t = triangles[i];
    const Eigen::Vector3d c = (shape.col(t[0]) + shape.col(t[1]) + shape.col(t[2])) / 3.0;
    order.push_back({view.towards_viewer.dot(c), static_cast<int>(i)});
  }
  std::sort(order.begin(), order.end());
  const int thickness = std::max(1, panel.cols / 300);
  for (const auto& [depth, i] : order) {
    (void)depth;
    const Eigen::Vector3i& t = triangles[i];
    const Eigen::Vector3d n =
        (shape.col(t[1]) - shape.col(t[0])).cross(shape.col(t[2]) - shape.col(t[0]));
    const double facing = n.norm() > 0 ? std::abs(n.normalized().dot(view.towards_viewer)) : 0;
    const double shade = 0.25 + 0.6 * facing;
    std::vector<cv::Point> polygon;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d p = at(t[k]);
      polygon.push_back(fixedPoint(p.x(), p.y()));
    }
    cv::fillConvexPoly(panel, polygon, cv::Scalar(215, 205, 195) * shade, cv::LINE_AA, kShift);
    cv::polylines(panel, polygon, true, colour, thickness, cv::LINE_AA, kShift);
  }
  const double font = std::max(0.35, panel.cols / 400.0);
  cv::putText(panel, view.name, cv::Point(6, static_cast<int>(6 + 22 * font)),
              cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
}

void drawInfo(cv::Mat& panel, const FitRecord& r) {
  const FitResult& f = r.fit;
  std::vector<std::string> lines;
  char buf[160];
  lines.push_back(algorithmName(f.algorithm) + "  " + fitStatusName(f.status));
  if (r.frame >= 0) {
    std::snprintf(buf, sizeof buf, "frame %d%s", r.frame, r.redetected ? "  re-detected" : "");
    lines.push_back(buf);
  }
  lines.push_back("init " + r.init);
  if (f.status != FitStatus::kNoFace) {
    std::snprintf(buf, sizeof buf, "%d iterations, %.0f ms", f.iterations, r.time_ms);
    lines.push_back(buf);
    std::snprintf(buf, sizeof buf, "error %.2f grey levels", f.error);
    lines.push_back(buf);
    std::snprintf(buf, sizeof buf, "yaw %.1f pitch %.1f roll %.1f", f.head_pose.yaw,
                  f.head_pose.pitch, f.head_pose.roll);
    lines.push_back(buf);
    const Eigen::Vector3d& t = f.head_pose.pdm_to_camera.t;
    std::snprintf(buf, sizeof buf, "t (%.0f, %.0f, %.0f) mm", t.x(), t.y(), t.z());
    lines.push_back(buf);
  }
  const double font = std::max(0.3, panel.cols / 560.0);
  const int step = static_cast<int>(std::ceil(26 * font)) + 2;
  int y = 8 + step;
  for (const std::string& line : lines) {
    cv::putText(panel, line, cv::Point(8, y), cv::FONT_HERSHEY_SIMPLEX, font,
                cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
    y += step;
  }
}

}  // namespace

Json cameraJson(const FitRecord& r) {
  if (r.camera_source.empty()) return nullptr;  // a 2D model's fit
  Json K = Json::array();
  for (int i = 0; i < 3; ++i) K.push_back({r.camera.K(i, 0), r.camera.K(i, 1), r.camera.K(i, 2)});
  return {
      {"K", K},
      {"distortion", std::vector<double>(r.camera.D.data(), r.camera.D.data() + r.camera.D.size())},
      {"size", {r.camera.width, r.camera.height}},
      {"source", r.camera_source}};
}

Json fitRecordJson(const FitRecord& r) {
  const FitResult& f = r.fit;
  // A 2D AAM's fit (PO / SIC 2D, and 2D+3D, whose 3D shape is up to scale: no mm, no depth).
  const bool is2d = (f.shape_camera.cols() == 0 || f.p3d.size() > 0) && !f.landmarks.empty();
  const bool fitted = f.status != FitStatus::kNoFace && !f.landmarks.empty();
  Json j;
  j["image"] = r.image;
  if (r.frame >= 0) {
    j["frame"] = r.frame;
    j["frame_time_s"] = r.frame_time_s;
    j["redetected"] = r.redetected;
    j["lost"] = r.lost;
    j["shape_refit"] = r.shape_refit;
  }
  j["image_size"] = {r.image_size.width, r.image_size.height};
  j["camera_rescaled"] = r.camera_rescaled;
  j["camera"] = cameraJson(r);
  j["algorithm"] = algorithmName(f.algorithm);
  j["status"] = fitStatusName(f.status);
  j["message"] = f.message;
  j["init"] = r.init;
  if (r.detection)
    j["detection_box"] = {{"x", r.detection->x},
                          {"y", r.detection->y},
                          {"width", r.detection->width},
                          {"height", r.detection->height},
                          {"detector", r.detector}};
  else
    j["detection_box"] = nullptr;
  j["starts_tried"] = r.starts_tried;
  j["iterations"] = f.iterations;
  j["level_iterations"] = f.level_iterations;
  j["error"] = fitted ? Json(f.error) : Json();
  j["cost"] = f.cost;
  j["visible_fraction"] = fitted ? Json(f.visible_fraction) : Json();
  Json landmarks = Json::array();
  for (const Eigen::Vector2d& p : f.landmarks) landmarks.push_back({p.x(), p.y()});
  j["landmarks"] = landmarks;
  j["shape_camera_mm"] = fitted && !is2d ? matrixToJson(f.shape_camera.transpose()) : Json::array();
  if (fitted && is2d) {
    // A 2D AAM has no 3D pose: its similarity N(x; q) instead (roll = its rotation).
    j["pose"] = nullptr;
    j["similarity"] = {{"q", vectorToJson(f.similarity)}, {"roll_deg", f.head_pose.roll}};
    if (f.p3d.size()) {
      // The 2D+3D AAM's 3D instance under its weak-perspective camera: in the camera's axes
      // at `scale` pixels per model unit, x and y the image position, z relative.
      const HeadPose& h = f.head_pose;
      j["shape3d"] = {{"p", vectorToJson(f.p3d)},
                      {"scale", f.weak_perspective_scale},
                      {"shape_px", matrixToJson(f.shape_camera.transpose())},
                      {"R", matrixToJson(h.pdm_to_camera.R)},
                      {"yaw_deg", h.yaw},
                      {"pitch_deg", h.pitch},
                      {"roll_deg", h.roll}};
    }
  } else if (fitted) {
    const HeadPose& h = f.head_pose;
    const Eigen::Vector3d& t = h.pdm_to_camera.t;
    j["pose"] = {{"R", matrixToJson(h.pdm_to_camera.R)},
                 {"t_mm", {t.x(), t.y(), t.z()}},
                 {"yaw_deg", h.yaw},
                 {"pitch_deg", h.pitch},
                 {"roll_deg", h.roll}};
  } else {
    j["pose"] = nullptr;
  }
  j["p"] = vectorToJson(f.p);
  j["lambda"] = vectorToJson(f.lambda);
  j["time_ms"] = r.time_ms;
  return j;
}

namespace {

FitStatus fitStatusNamed(const std::string& name) {
  for (FitStatus s : {FitStatus::kConverged, FitStatus::kIterationLimit, FitStatus::kDiverged,
                      FitStatus::kNoFace})
    if (fitStatusName(s) == name) return s;
  throw Error("unknown status '" + name + "'");
}

// A number that fitRecordJson may have written as null (a non-finite value, or none).
double numberOr(const Json& j, double fallback) {
  return j.is_number() ? j.get<double>() : fallback;
}

}  // namespace

FitRecord fitRecordFromJson(const Json& j) {
  FitRecord r;
  try {
    r.image = j.at("image").get<std::string>();
    if (j.contains("frame")) {
      r.frame = j.at("frame").get<int>();
      r.frame_time_s = numberOr(j.at("frame_time_s"), -1);
      r.redetected = j.at("redetected").get<bool>();
      r.lost = j.value("lost", false);
      r.shape_refit = j.value("shape_refit", false);
    }
    r.image_size =
        cv::Size(j.at("image_size").at(0).get<int>(), j.at("image_size").at(1).get<int>());
    r.camera_rescaled = j.at("camera_rescaled").get<bool>();
    r.init = j.at("init").get<std::string>();
    if (const Json& box = j.at("detection_box"); !box.is_null()) {
      r.detection = cv::Rect(box.at("x").get<int>(), box.at("y").get<int>(),
                             box.at("width").get<int>(), box.at("height").get<int>());
      r.detector = box.at("detector").get<std::string>();
    }
    r.starts_tried = j.value("starts_tried", 1);  // not in the records of 0.1 before it
    r.time_ms = j.at("time_ms").get<double>();
    FitResult& f = r.fit;
    f.algorithm = algorithmFromName(j.at("algorithm").get<std::string>());
    f.status = fitStatusNamed(j.at("status").get<std::string>());
    f.message = j.at("message").get<std::string>();
    f.iterations = j.at("iterations").get<int>();
    f.level_iterations = j.at("level_iterations").get<std::vector<int>>();
    f.error = numberOr(j.at("error"), 0);
    for (const Json& c : j.at("cost")) f.cost.push_back(numberOr(c, NAN));
    f.visible_fraction = numberOr(j.at("visible_fraction"), 1);
    for (const Json& xy : j.at("landmarks"))
      f.landmarks.emplace_back(xy.at(0).get<double>(), xy.at(1).get<double>());
    const Json& shape = j.at("shape_camera_mm");
    const Eigen::MatrixXd points = shape.empty() ? Eigen::MatrixXd(0, 3) : matrixFromJson(shape);
    if (points.cols() != 3)
      throw Error("a 3D shape of " + std::to_string(points.cols()) + " columns");
    f.shape_camera = points.transpose();
    if (const Json& pose = j.at("pose"); !pose.is_null()) {
      const Eigen::MatrixXd R = matrixFromJson(pose.at("R"));
      const Eigen::VectorXd t = vectorFromJson(pose.at("t_mm"));
      if (R.rows() != 3 || R.cols() != 3 || t.size() != 3) throw Error("a pose that is not 3D");
      f.head_pose.pdm_to_camera = {R, t};
      f.head_pose.yaw = pose.at("yaw_deg").get<double>();
      f.head_pose.pitch = pose.at("pitch_deg").get<double>();
      f.head_pose.roll = pose.at("roll_deg").get<double>();
    }
    if (j.contains("similarity")) {
      const Eigen::VectorXd q = vectorFromJson(j.at("similarity").at("q"));
      if (q.size() != 4) throw Error("a similarity of " + std::to_string(q.size()) + " values");
      f.similarity = q;
      f.head_pose.roll = j.at("similarity").at("roll_deg").get<double>();
    }
    if (j.contains("shape3d")) {
      const Json& s = j.at("shape3d");
      f.p3d = vectorFromJson(s.at("p"));
      f.weak_perspective_scale = s.at("scale").get<double>();
      const Eigen::MatrixXd px = matrixFromJson(s.at("shape_px"));
      const Eigen::MatrixXd R = matrixFromJson(s.at("R"));
      if (px.cols() != 3 || R.rows() != 3 || R.cols() != 3)
        throw Error("a 2D+3D shape that is not 3D");
      f.shape_camera = px.transpose();
      f.head_pose.pdm_to_camera = {R, Eigen::Vector3d::Zero()};
      f.head_pose.yaw = s.at("yaw_deg").get<double>();
      f.head_pose.pitch = s.at("pitch_deg").get<double>();
      f.head_pose.roll = s.at("roll_deg").get<double>();
    }
    f.p = vectorFromJson(j.at("p"));
    f.lambda = vectorFromJson(j.at("lambda"));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(std::string("not a fit record of aam25d-fit: ") + e.what());
  }
  return r;
}

Landmarks2D fitLandmarks(const Model& model, const FitResult& fit) {
  Landmarks2D l;
  l.points = fit.landmarks;
  l.scheme = model.landmark_scheme;
  return l;
}

cv::Mat drawFitOverlay(const cv::Mat& image, const Model& model, const FitRecord& record) {
  const cv::Mat input = toBgr8(image);
  const int W = input.cols, H = input.rows;
  const int P = (H + 1) / 2;  // panel side
  const int left = W + W % 2;
  cv::Mat canvas(2 * P, left + 2 * P, CV_8UC3, cv::Scalar(28, 28, 28));
  input.copyTo(canvas(cv::Rect(0, 0, W, H)));
  const FitResult& f = record.fit;
  const cv::Scalar colour = statusColour(f.status);
  if (record.detection)
    cv::rectangle(canvas, *record.detection, cv::Scalar(230, 160, 60), std::max(1, H / 400),
                  cv::LINE_AA);
  const int v = static_cast<int>(f.landmarks.size());
  const bool fitted = f.status != FitStatus::kNoFace && v == model.vertexCount();
  if (fitted) {
    cv::Mat view = canvas(cv::Rect(0, 0, W, H));
    const int thickness = std::max(1, H / 500);
    for (const auto& [a, b] : meshEdges(model.triangles)) {
      if (a >= v || b >= v) continue;
      cv::line(view, fixedPoint(f.landmarks[a].x(), f.landmarks[a].y()),
               fixedPoint(f.landmarks[b].x(), f.landmarks[b].y()), colour, thickness, cv::LINE_AA,
               kShift);
    }
    const int radius = std::max(2, H / 250);
    for (const Eigen::Vector2d& p : f.landmarks)
      cv::circle(view, fixedPoint(p.x(), p.y()), static_cast<int>(radius * kOne),
                 cv::Scalar(40, 40, 240), -1, cv::LINE_AA, kShift);
  }
  if (fitted && f.shape_camera.cols() == v) {  // 2.5D: the 3D mesh from three sides
    const Eigen::Vector3d lo = f.shape_camera.rowwise().minCoeff();
    const Eigen::Vector3d hi = f.shape_camera.rowwise().maxCoeff();
    const Eigen::Vector3d centre = 0.5 * (lo + hi), extent = hi - lo;
    const double mm_to_px = 0.85 * P / std::max(1e-6, extent.maxCoeff());
    const View views[3] = {
        {"front", {1, 0, 0}, {0, 1, 0}, {0, 0, -1}},
        {"side", {0, 0, 1}, {0, 1, 0}, {1, 0, 0}},
        {"top", {1, 0, 0}, {0, 0, -1}, {0, -1, 0}},
    };
    const cv::Point origins[3] = {{left, 0}, {left + P, 0}, {left, P}};
    for (int i = 0; i < 3; ++i) {
      cv::Mat panel = canvas(cv::Rect(origins[i], cv::Size(P, P)));
      drawMeshView(panel, views[i], f.shape_camera, model.triangles, mm_to_px, centre, colour);
    }
  }
  cv::Mat info = canvas(cv::Rect(left + P, P, P, P));
  drawInfo(info, record);
  // Thin separators between the panels.
  const cv::Scalar line(70, 70, 70);
  cv::line(canvas, {left, 0}, {left, 2 * P - 1}, line);
  cv::line(canvas, {left + P, 0}, {left + P, 2 * P - 1}, line);
  cv::line(canvas, {left, P}, {left + 2 * P - 1, P}, line);
  return canvas;
}

void writeJsonFile(const std::string& path, const Json& json) {
  writeFileAtomically(path, [&](std::ostream& out) { out << json.dump(2) << "\n"; });
}

void writeImageFile(const std::string& path, const cv::Mat& image) {
  writePathAtomically(path, [&](const std::string& tmp) {
    bool ok = false;
    try {
      ok = cv::imwrite(tmp, image);
    } catch (const cv::Exception& e) {
      throw Error(path, std::string("cannot write the image: ") + e.what());
    }
    if (!ok) throw Error(path, "cannot write the image");
  });
}

void prepareOutputFolder(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw Error(dir, "the output path exists and is not a folder");
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw Error(dir,
                "cannot create the output folder" + (ec ? ": " + ec.message() : std::string()));
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw Error(dir, "the output folder is not writable");
}

}  // namespace aam25d
