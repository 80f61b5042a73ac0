#include "datasets/synthetic_captures.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "common/atomic_file.h"
#include "common/eigen_json.h"
#include "common/error.h"
#include "datasets/landmark_io.h"
#include "datasets/synthetic_render.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr double kDeg = M_PI / 180.0;
constexpr int kTruthVersion = 1;
constexpr double kOcclusionMarginMm = 1.0;  // a surface this far in front hides a landmark

std::string numbered(const std::string& prefix, int i) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%s_%03d", prefix.c_str(), i);
  return buf;
}

Eigen::Matrix3d eulerZYX(double yaw, double pitch, double roll) {
  // Camera axes: yaw about y (down), pitch about x (right), roll about z (forward).
  return (Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Camera-from-world pose of a camera at `centre` looking at `target`, image y along world y.
RigidTransform lookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  RigidTransform T;
  T.R.row(0) = x.transpose();
  T.R.row(1) = y.transpose();
  T.R.row(2) = z.transpose();
  T.t = -T.R * centre;
  return T;
}

// World frame: midway between the cameras, axes as camera axes, the face point on +z.
std::vector<RigidTransform> cameraFromWorld(const SyntheticCaptureParams& p) {
  std::vector<RigidTransform> poses;
  const Eigen::Vector3d target(0, 0, p.face_distance_mm);
  for (int i = 0; i < p.num_cameras; ++i) {
    const double x = (i - 0.5 * (p.num_cameras - 1)) * p.baseline_mm;
    poses.push_back(lookAt(Eigen::Vector3d(x, 0, 0), target));
  }
  return poses;
}

void checkParams(const SyntheticCaptureParams& p) {
  const char* what = "synthetic captures";
  if (p.num_cameras < 1 || p.num_cameras > 9) throw Error(what, "num_cameras must be 1..9");
  if (p.num_faces < 0 || p.num_board_views < 0) throw Error(what, "negative image counts");
  if (p.image_width < 32 || p.image_height < 32) throw Error(what, "image size below 32x32");
  if (!(p.focal_px > 0) || !(p.face_distance_mm > 0) || !(p.board_square_mm > 0)) {
    throw Error(what, "focal length, face distance and square size must be positive");
  }
  if (p.landmark_noise_px < 0 || p.pixel_noise < 0) throw Error(what, "negative noise");
  if (p.num_shape_modes < 1) throw Error(what, "num_shape_modes must be at least 1");
}

bool inside(const Camera& c, const Eigen::Vector2d& p, double margin) {
  return p.x() >= margin && p.y() >= margin && p.x() <= c.width - 1 - margin &&
         p.y() <= c.height - 1 - margin;
}

// Whether mesh vertex `vertex` is seen from the camera centre: no triangle (other than those
// touching it) crosses the line of sight more than 1 mm in front of it. Exact ray casting, so it
// does not depend on the raster resolution at steep spots such as the lip seam.
bool vertexVisible(const TexturedMesh& mesh, const Points3& cam_vertices, int vertex) {
  const Eigen::Vector3d X = cam_vertices.col(vertex);
  const double t_max = 1.0 - kOcclusionMarginMm / X.norm();
  for (const Eigen::Vector3i& tri : mesh.triangles) {
    if (tri[0] == vertex || tri[1] == vertex || tri[2] == vertex) continue;
    // Moller-Trumbore with the ray 0 + t X.
    const Eigen::Vector3d a = cam_vertices.col(tri[0]);
    const Eigen::Vector3d e1 = cam_vertices.col(tri[1]) - a, e2 = cam_vertices.col(tri[2]) - a;
    const Eigen::Vector3d p = X.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-12) continue;
    const Eigen::Vector3d s = -a;
    const double u = s.dot(p) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = X.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    const double t = e2.dot(q) / det;
    if (t > 0 && t < t_max) return false;
  }
  return true;
}

void writeImage(const std::string& path, const cv::Mat& image) {
  writePathAtomically(path, [&](const std::string& tmp) {
    if (!cv::imwrite(tmp, image)) throw Error(path, "cannot write the image");
  });
}

json toJson(const Eigen::MatrixXd& M) { return matrixToJson(M); }
json toJson(const Eigen::VectorXd& v) { return vectorToJson(v); }
json toJson(const RigidTransform& T) {
  const Eigen::AngleAxisd aa(T.R);
  const Eigen::Vector3d w = aa.angle() * aa.axis();
  return {{"R", toJson(Eigen::MatrixXd(T.R))},
          {"t", toJson(Eigen::VectorXd(T.t))},
          {"q", {w.x(), w.y(), w.z(), T.t.x(), T.t.y(), T.t.z()}}};
}
json toJson(const std::vector<Eigen::Vector2d>& pts) {
  json a = json::array();
  for (const auto& p : pts) a.push_back({p.x(), p.y()});
  return a;
}

Eigen::MatrixXd matrixFrom(const json& j) { return matrixFromJson(j); }
Eigen::VectorXd vectorFrom(const json& j) { return vectorFromJson(j); }
RigidTransform poseFrom(const json& j) {
  RigidTransform T;
  T.R = matrixFrom(j.at("R"));
  T.t = vectorFrom(j.at("t"));
  return T;
}
std::vector<Eigen::Vector2d> pointsFrom(const json& j) {
  std::vector<Eigen::Vector2d> pts;
  for (const auto& p : j) pts.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
  return pts;
}

json paramsJson(const SyntheticCaptureParams& p) {
  return {{"num_cameras", p.num_cameras},
          {"num_faces", p.num_faces},
          {"num_board_views", p.num_board_views},
          {"landmark_noise_px", p.landmark_noise_px},
          {"seed", p.seed},
          {"image_width", p.image_width},
          {"image_height", p.image_height},
          {"focal_px", p.focal_px},
          {"distortion", p.distortion},
          {"baseline_mm", p.baseline_mm},
          {"face_distance_mm", p.face_distance_mm},
          {"max_head_rotation_deg", p.max_head_rotation_deg},
          {"face_jitter_mm", p.face_jitter_mm},
          {"num_shape_modes", p.num_shape_modes},
          {"board_inner_corners", {p.board_inner_corners.width, p.board_inner_corners.height}},
          {"board_square_mm", p.board_square_mm},
          {"pixel_noise", p.pixel_noise},
          {"shading", p.shading},
          {"texture_size", p.texture_size}};
}

SyntheticCaptureParams paramsFrom(const json& j) {
  SyntheticCaptureParams p;
  p.num_cameras = j.at("num_cameras");
  p.num_faces = j.at("num_faces");
  p.num_board_views = j.at("num_board_views");
  p.landmark_noise_px = j.at("landmark_noise_px");
  p.seed = j.at("seed");
  p.image_width = j.at("image_width");
  p.image_height = j.at("image_height");
  p.focal_px = j.at("focal_px");
  p.distortion = j.at("distortion");
  p.baseline_mm = j.at("baseline_mm");
  p.face_distance_mm = j.at("face_distance_mm");
  p.max_head_rotation_deg = j.at("max_head_rotation_deg");
  p.face_jitter_mm = j.at("face_jitter_mm");
  p.num_shape_modes = j.at("num_shape_modes");
  p.board_inner_corners =
      cv::Size(j.at("board_inner_corners").at(0), j.at("board_inner_corners").at(1));
  p.board_square_mm = j.at("board_square_mm");
  p.pixel_noise = j.at("pixel_noise");
  p.shading = j.at("shading");
  p.texture_size = j.at("texture_size");
  return p;
}

json truthJson(const SyntheticCaptureTruth& truth) {
  json cams = json::array();
  for (size_t i = 0; i < truth.rig.size(); ++i) {
    const Camera& c = truth.rig.cameras[i];
    cams.push_back({{"name", truth.camera_names[i]},
                    {"K", toJson(Eigen::MatrixXd(c.K))},
                    {"D", toJson(c.D)},
                    {"width", c.width},
                    {"height", c.height},
                    {"pose_from_cam1", toJson(truth.rig.poses[i])}});
  }
  json boards = json::array();
  for (const SyntheticBoardView& b : truth.boards) {
    json corners = json::array();
    for (const auto& c : b.corners) corners.push_back(toJson(c));
    boards.push_back({{"name", b.name}, {"pose_cam1", toJson(b.pose)}, {"corners", corners}});
  }
  json modes = json::array();
  for (Eigen::Index j = 0; j < truth.model.modes.cols(); ++j) {
    modes.push_back(toJson(Eigen::VectorXd(truth.model.modes.col(j))));
  }
  json faces = json::array();
  for (const SyntheticFace& f : truth.faces) {
    json exact = json::array(), noisy = json::array(), visible = json::array();
    for (size_t i = 0; i < f.landmarks2d.size(); ++i) {
      exact.push_back(toJson(f.landmarks2d[i]));
      noisy.push_back(toJson(f.noisy[i].points));
      visible.push_back(f.visible[i]);
    }
    faces.push_back({{"name", f.name},
                     {"params", toJson(f.params)},
                     {"head_pose", toJson(f.head_pose)},
                     {"landmarks3d_cam1", toJson(Eigen::MatrixXd(f.landmarks3d.transpose()))},
                     {"landmarks2d", exact},
                     {"landmarks2d_noisy", noisy},
                     {"visible", visible}});
  }
  return {{"format", "aam25d-synthetic-truth"},
          {"version", kTruthVersion},
          {"units", "mm; pixels with (0,0) at the centre of the top-left pixel"},
          {"params", paramsJson(truth.params)},
          {"cameras", cams},
          {"board",
           {{"inner_corners",
             {truth.params.board_inner_corners.width, truth.params.board_inner_corners.height}},
            {"square_mm", truth.params.board_square_mm},
            {"corner_order", "row-major, corner (r, c) at (c * square, r * square, 0)"},
            {"views", boards}}},
          {"shape_model",
           {{"layout", "X1..Xv, Y1..Yv, Z1..Zv; face frame: x right, y down, z away from viewer"},
            {"mean", toJson(truth.model.mean)},
            {"modes", modes},
            {"stddev", toJson(truth.model.stddev)}}},
          {"landmark_scheme", "ibug68"},
          {"landmark_vertices", truth.landmark_vertices},
          {"faces", faces}};
}

}  // namespace

Rig makeSyntheticRig(const SyntheticCaptureParams& p) {
  checkParams(p);
  std::mt19937 rng(p.seed * 2654435761u + 17u);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<RigidTransform> from_world = cameraFromWorld(p);
  Rig rig;
  for (int i = 0; i < p.num_cameras; ++i) {
    Camera c;
    c.width = p.image_width;
    c.height = p.image_height;
    const double fx = p.focal_px * (1.0 + 0.01 * u(rng));
    c.K << fx, 0, 0.5 * (p.image_width - 1) + 8.0 * u(rng),                         //
        0, fx * (1.0 + 0.002 * u(rng)), 0.5 * (p.image_height - 1) + 6.0 * u(rng),  //
        0, 0, 1;
    c.D = Eigen::VectorXd::Zero(5);
    c.D << -0.10 + 0.02 * u(rng), 0.08 + 0.02 * u(rng), 0.0005 * u(rng), 0.0005 * u(rng), 0.0;
    c.D *= p.distortion;
    rig.cameras.push_back(c);
    rig.poses.push_back(from_world[i] * from_world[0].inverse());
    rig.camera_rms.push_back(0.0);
  }
  rig.poses[0] = RigidTransform();  // exactly, not to rounding
  return rig;
}

namespace {

// What the board and face passes of generateSyntheticCaptures share: the output folder, the
// parameters, the mesh and its texture, the cameras' undistortion maps and poses, and one random
// stream (the boards draw from it first, then the faces).
struct CaptureRun {
  const std::string& out_dir;
  const SyntheticCaptureParams& params;
  const TexturedMesh& mesh;
  const cv::Mat& tex;
  const std::vector<UndistortionMap>& maps;
  const std::vector<RigidTransform>& from_world;
  std::mt19937& rng;
  std::uniform_real_distribution<double>& u;
  std::normal_distribution<double>& normal;
  const std::function<void()>& step;
};

void renderBoardViews(const CaptureRun& run, SyntheticCaptureTruth* truth_out) {
  const SyntheticCaptureParams& params = run.params;
  const std::vector<UndistortionMap>& maps = run.maps;
  const std::vector<RigidTransform>& from_world = run.from_world;
  const std::string& out_dir = run.out_dir;
  std::mt19937& rng = run.rng;
  std::uniform_real_distribution<double>& u = run.u;
  SyntheticCaptureTruth& truth = *truth_out;
  const int n = params.num_cameras;
  auto step = run.step;
  // Chessboard views: random poses around the face point, kept only when the whole board (margin
  // included) is well inside every camera, so detection can succeed everywhere.
  const cv::Size corners = params.board_inner_corners;
  const double s = params.board_square_mm;
  const Eigen::Vector3d board_centre(0.5 * (corners.width - 1) * s, 0.5 * (corners.height - 1) * s,
                                     0);
  std::vector<Eigen::Vector3d> outline;
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) {
      outline.emplace_back(a ? corners.width * s + s : -2 * s, b ? corners.height * s + s : -2 * s,
                           0);
    }
  }
  for (int v = 0; v < params.num_board_views; ++v) {
    RigidTransform world_from_board;
    bool ok = false;
    for (int attempt = 0; attempt < 2000 && !ok; ++attempt) {
      world_from_board.R = eulerZYX(30 * kDeg * u(rng), 30 * kDeg * u(rng), 20 * kDeg * u(rng));
      // Near and far views, off-centre too, so calibration sees the distortion at the edges.
      const Eigen::Vector3d centre(120 * u(rng), 90 * u(rng),
                                   params.face_distance_mm - 70 + 150 * u(rng));
      world_from_board.t = centre - world_from_board.R * board_centre;
      ok = true;
      for (int i = 0; i < n && ok; ++i) {
        const RigidTransform cam_from_board = from_world[i] * world_from_board;
        // Not too oblique for the detector: the board normal within 55 degrees of the view ray.
        const Eigen::Vector3d ray = cam_from_board.apply(board_centre).normalized();
        ok = std::abs(ray.dot(cam_from_board.R.col(2))) > std::cos(55 * kDeg);
        for (const Eigen::Vector3d& X : outline) {
          const Eigen::Vector3d Xc = cam_from_board.apply(X);
          ok = ok && Xc.z() > 1 &&
               inside(truth.rig.cameras[i], projectPoint(truth.rig.cameras[i], Xc), 10);
        }
      }
    }
    if (!ok)
      throw Error("synthetic captures", "no chessboard pose fits all cameras; board too big?");
    SyntheticBoardView view;
    view.name = numbered("board", v);
    view.pose = from_world[0] * world_from_board;
    for (int i = 0; i < n; ++i) {
      const Camera& cam = truth.rig.cameras[i];
      const RigidTransform cam_from_board = truth.rig.poses[i] * view.pose;
      view.corners.push_back(chessboardCornerPixels(cam, cam_from_board, corners, s));
      if (!params.board_images) continue;
      ChessboardRenderParams rp;
      cv::cvtColor(makeProceduralBackground(cv::Size(cam.width, cam.height),
                                            params.seed * 7919u + v * 31u + i),
                   rp.background_image, cv::COLOR_BGR2GRAY);
      rp.noise_sigma = params.pixel_noise;
      rp.noise_seed = params.seed * 104729u + v * 97u + i;
      rp.undistortion = &maps[i];
      const cv::Mat image = renderChessboard(cam, cam_from_board, corners, s, rp);
      writeImage(
          (fs::path(out_dir) / "calib" / truth.camera_names[i] / (view.name + ".png")).string(),
          image);
      step();
    }
    truth.boards.push_back(std::move(view));
  }
}

void renderFaces(const CaptureRun& run, SyntheticCaptureTruth* truth_out) {
  const SyntheticCaptureParams& params = run.params;
  const TexturedMesh& mesh = run.mesh;
  const cv::Mat& tex = run.tex;
  const std::vector<UndistortionMap>& maps = run.maps;
  const std::vector<RigidTransform>& from_world = run.from_world;
  const std::string& out_dir = run.out_dir;
  std::mt19937& rng = run.rng;
  std::uniform_real_distribution<double>& u = run.u;
  std::normal_distribution<double>& normal = run.normal;
  SyntheticCaptureTruth& truth = *truth_out;
  const int n = params.num_cameras;
  auto step = run.step;
  // Faces: a shape from the model, a random head pose near the face point, rendered in every
  // camera; landmarks are the exact projections of the landmark vertices, plus noise in .pts.
  const double max_rot = params.max_head_rotation_deg * kDeg;
  for (int f = 0; f < params.num_faces; ++f) {
    SyntheticFace face;
    face.name = numbered("face", f);
    face.shape = sampleSyntheticFace(truth.model, rng, &face.params);
    RigidTransform world_from_face;
    world_from_face.R = eulerZYX(max_rot * u(rng), max_rot * u(rng), max_rot * u(rng));
    world_from_face.t =
        Eigen::Vector3d(params.face_jitter_mm * u(rng), params.face_jitter_mm * u(rng),
                        params.face_distance_mm + params.face_jitter_mm * u(rng));
    face.head_pose = from_world[0] * world_from_face;
    const Points3 vertices = shapeToPoints(face.shape);
    face.landmarks3d.resize(3, static_cast<Eigen::Index>(truth.landmark_vertices.size()));
    for (size_t k = 0; k < truth.landmark_vertices.size(); ++k) {
      face.landmarks3d.col(k) = face.head_pose.apply(vertices.col(truth.landmark_vertices[k]));
    }
    for (int i = 0; i < n; ++i) {
      const Camera& cam = truth.rig.cameras[i];
      const RigidTransform cam_from_face = truth.rig.poses[i] * face.head_pose;
      MeshRenderParams rp;
      rp.background_image = makeProceduralBackground(cv::Size(cam.width, cam.height),
                                                     params.seed * 6271u + f * 53u + i);
      rp.noise_sigma = params.pixel_noise;
      rp.noise_seed = params.seed * 15485863u + f * 101u + i;
      rp.shading = params.shading;
      rp.undistortion = &maps[i];
      const cv::Mat image = renderTexturedMesh(cam, cam_from_face, mesh, vertices, tex, rp);
      Points3 cam_vertices(3, vertices.cols());
      for (Eigen::Index k = 0; k < vertices.cols(); ++k) {
        cam_vertices.col(k) = cam_from_face.apply(vertices.col(k));
      }

      std::vector<Eigen::Vector2d> exact;
      std::vector<bool> visible;
      Landmarks2D noisy;
      noisy.scheme = "ibug68";
      for (Eigen::Index k = 0; k < face.landmarks3d.cols(); ++k) {
        const Eigen::Vector3d Xc = truth.rig.poses[i].apply(face.landmarks3d.col(k));
        const Eigen::Vector2d p = projectPoint(cam, Xc);
        exact.push_back(p);
        visible.push_back(inside(cam, p, 0) &&
                          vertexVisible(mesh, cam_vertices, truth.landmark_vertices[k]));
        noisy.points.push_back(p + params.landmark_noise_px *
                                       Eigen::Vector2d(normal(rng), normal(rng)));
      }
      const fs::path base = fs::path(out_dir) / "faces" / truth.camera_names[i] / face.name;
      writeImage(base.string() + ".png", image);
      noisy.source = base.string() + ".pts";
      writePts(noisy.source, noisy);
      face.landmarks2d.push_back(std::move(exact));
      face.visible.push_back(std::move(visible));
      face.noisy.push_back(std::move(noisy));
      step();
    }
    truth.faces.push_back(std::move(face));
  }
}

}  // namespace

SyntheticCaptureTruth generateSyntheticCaptures(
    const std::string& out_dir, const SyntheticCaptureParams& params, const TexturedMesh& mesh,
    const cv::Mat& texture, const std::function<void(int done, int total)>& progress) {
  checkParams(params);
  SyntheticCaptureTruth truth;
  truth.params = params;
  truth.rig = makeSyntheticRig(params);
  truth.model = makeSyntheticFaceModel(mesh, params.seed, params.num_shape_modes);
  truth.landmark_vertices = ibug68LandmarkVertices();
  const int n = params.num_cameras;
  for (int i = 0; i < n; ++i) truth.camera_names.push_back("cam" + std::to_string(i + 1));
  const cv::Mat tex = texture.empty() ? makeProceduralFaceTexture(mesh, truth.landmark_vertices,
                                                                  params.texture_size, params.seed)
                                      : texture;

  std::error_code ec;
  for (const char* kind : {"calib", "faces"}) {
    for (const std::string& cam : truth.camera_names) {
      const fs::path dir = fs::path(out_dir) / kind / cam;
      fs::create_directories(dir, ec);
      if (ec) throw Error(dir.string(), "cannot create the folder: " + ec.message());
    }
  }
  writeImage((fs::path(out_dir) / "texture.png").string(), tex);

  std::vector<UndistortionMap> maps;
  for (const Camera& c : truth.rig.cameras) maps.push_back(makeUndistortionMap(c));
  const std::vector<RigidTransform> from_world = cameraFromWorld(params);
  const int total = ((params.board_images ? params.num_board_views : 0) + params.num_faces) * n;
  int done = 0;
  const std::function<void()> step = [&] {
    ++done;
    if (progress) progress(done, total);
  };

  std::mt19937 rng(params.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const CaptureRun run{out_dir, params, mesh, tex, maps, from_world, rng, u, normal, step};
  renderBoardViews(run, &truth);
  renderFaces(run, &truth);

  const std::string truth_path = (fs::path(out_dir) / "truth.json").string();
  writeFileAtomically(truth_path,
                      [&](std::ostream& os) { os << truthJson(truth).dump(1) << '\n'; });
  return truth;
}

SyntheticCaptureTruth readSyntheticCaptureTruth(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path, "cannot open the truth file");
  SyntheticCaptureTruth truth;
  try {
    const json j = json::parse(in);
    if (j.value("format", "") != "aam25d-synthetic-truth") {
      throw Error(path, "not an aam25d synthetic truth file");
    }
    if (j.at("version") != kTruthVersion) {
      throw Error(path, "truth format version " + j.at("version").dump() + " is not supported (" +
                            std::to_string(kTruthVersion) + " is)");
    }
    truth.params = paramsFrom(j.at("params"));
    for (const json& c : j.at("cameras")) {
      Camera cam;
      cam.K = matrixFrom(c.at("K"));
      cam.D = vectorFrom(c.at("D"));
      cam.width = c.at("width");
      cam.height = c.at("height");
      truth.rig.cameras.push_back(cam);
      truth.rig.poses.push_back(poseFrom(c.at("pose_from_cam1")));
      truth.rig.camera_rms.push_back(0.0);
      truth.camera_names.push_back(c.at("name"));
    }
    const json& sm = j.at("shape_model");
    truth.model.mean = vectorFrom(sm.at("mean"));
    truth.model.stddev = vectorFrom(sm.at("stddev"));
    truth.model.modes.resize(truth.model.mean.size(),
                             static_cast<Eigen::Index>(sm.at("modes").size()));
    for (size_t k = 0; k < sm.at("modes").size(); ++k) {
      const Eigen::VectorXd m = vectorFrom(sm.at("modes").at(k));
      if (m.size() != truth.model.mean.size()) throw Error(path, "a shape mode has the wrong size");
      truth.model.modes.col(static_cast<Eigen::Index>(k)) = m;
    }
    truth.landmark_vertices = j.at("landmark_vertices").get<std::vector<int>>();
    for (const json& b : j.at("board").at("views")) {
      SyntheticBoardView view;
      view.name = b.at("name");
      view.pose = poseFrom(b.at("pose_cam1"));
      for (const json& c : b.at("corners")) view.corners.push_back(pointsFrom(c));
      truth.boards.push_back(std::move(view));
    }
    const fs::path root = fs::path(path).parent_path();
    for (const json& fj : j.at("faces")) {
      SyntheticFace face;
      face.name = fj.at("name");
      face.params = vectorFrom(fj.at("params"));
      face.shape = synthesizeFace(truth.model, face.params);
      face.head_pose = poseFrom(fj.at("head_pose"));
      face.landmarks3d = matrixFrom(fj.at("landmarks3d_cam1")).transpose();
      for (size_t i = 0; i < fj.at("landmarks2d").size(); ++i) {
        face.landmarks2d.push_back(pointsFrom(fj.at("landmarks2d").at(i)));
        Landmarks2D noisy;
        noisy.points = pointsFrom(fj.at("landmarks2d_noisy").at(i));
        noisy.scheme = "ibug68";
        noisy.source = (root / "faces" / truth.camera_names.at(i) / (face.name + ".pts")).string();
        face.noisy.push_back(std::move(noisy));
        face.visible.push_back(fj.at("visible").at(i).get<std::vector<bool>>());
      }
      truth.faces.push_back(std::move(face));
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path, std::string("malformed truth file: ") + e.what());
  }
  return truth;
}

}  // namespace aam25d
