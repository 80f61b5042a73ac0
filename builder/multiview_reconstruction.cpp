#include "builder/multiview_reconstruction.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <regex>

#include "builder/contour_landmarks.h"
#include "common/error.h"
#include "common/image_file.h"
#include "common/projection.h"
#include "datasets/image_folder.h"
#include "datasets/landmark_io.h"

namespace aam25d {

namespace {

namespace fs = std::filesystem;

using Pose6 = std::array<double, 6>;  // angle-axis, translation (subject frame -> view camera)

// The views' camera: focal f, the principal point at the image centre, no distortion or skew.
Camera pinholeCamera(double f, const Eigen::Vector2d& centre) {
  Camera camera;
  camera.K << f, 0, centre.x(), 0, f, centre.y(), 0, 0, 1;
  camera.D.resize(0);
  return camera;
}

// One landmark in one view: pinhole with focal f and the principal point at the image centre.
struct ViewResidual {
  ViewResidual(const Eigen::Vector2d& observed, const Eigen::Vector2d& centre)
      : observed(observed), centre(centre) {}

  template <typename T>
  bool operator()(const T* f, const T* pose, const T* X, T* residual) const {
    T Xc[3];
    ceres::AngleAxisRotatePoint(pose, X, Xc);
    for (int r = 0; r < 3; ++r) Xc[r] += pose[3 + r];
    if (Xc[2] <= T(1e-6)) return false;
    // The camera model (common/projection.h) without distortion or skew.
    const T intrinsics[5] = {f[0], f[0], T(centre.x()), T(centre.y()), T(0)};
    const T d[kDistortionCoefficients] = {T(0), T(0), T(0), T(0), T(0), T(0), T(0), T(0)};
    T pixel[2];
    imgFromCamT(intrinsics, d, Xc, pixel);
    residual[0] = pixel[0] - T(observed.x());
    residual[1] = pixel[1] - T(observed.y());
    return true;
  }

  Eigen::Vector2d observed, centre;
};

// The scale gauge: weight * (distance between the eye-outline centres - target). The images are
// blind to a subject's scale, so at the optimum this residual is exactly zero; it only removes
// the rank deficiency. Parameter blocks: the points of eye 0, then those of eye 1.
struct IpdResidual {
  IpdResidual(int left_count, int right_count, double target, double weight)
      : counts{left_count, right_count}, target(target), weight(weight) {}

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    T centre[2][3];
    int block = 0;
    for (int e = 0; e < 2; ++e) {
      for (int r = 0; r < 3; ++r) centre[e][r] = T(0);
      for (int k = 0; k < counts[e]; ++k, ++block)
        for (int r = 0; r < 3; ++r) centre[e][r] += params[block][r];
      for (int r = 0; r < 3; ++r) centre[e][r] /= T(counts[e]);
    }
    T d2 = T(0);
    for (int r = 0; r < 3; ++r) d2 += (centre[0][r] - centre[1][r]) * (centre[0][r] - centre[1][r]);
    residual[0] = T(weight) * (sqrt(d2) - T(target));
    return true;
  }

  int counts[2];
  double target, weight;
};

struct SubjectState {
  Points3 X;                 // 3 x v, subject frame (first view's camera), mm
  std::vector<Pose6> poses;  // per view; [0] stays the identity
};

RigidTransform toRigid(const Pose6& q) {
  RigidTransform T;
  const Eigen::Vector3d w(q[0], q[1], q[2]);
  const double angle = w.norm();
  T.R = angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                  : Eigen::Matrix3d::Identity();
  T.t = Eigen::Vector3d(q[3], q[4], q[5]);
  return T;
}

Eigen::Vector3d eyeCentre(const Points3& X, const std::vector<int>& group) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : group) c += X.col(i);
  return c / static_cast<double>(group.size());
}

Eigen::Vector2d eyeCentre2d(const Landmarks2D& lm, const std::vector<int>& group) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (int i : group) c += lm.points[i];
  return c / static_cast<double>(group.size());
}

// Scales a subject's points and translations together: the images stay the same.
void scaleSubject(SubjectState& s, double factor) {
  s.X *= factor;
  for (Pose6& q : s.poses)
    for (int r = 3; r < 6; ++r) q[r] *= factor;
}

// The generic start: the first view's landmarks back-projected (at focal f) onto an ellipsoid
// cap the size of the face, at the depth where the eyes are ipd_mm apart; the cap is as deep as
// 0.9 x its half width, so that the outer contour lies about where a head's sides are.
Points3 initialShape(const Landmarks2D& lm, double f, const Eigen::Vector2d& centre,
                     const std::vector<std::vector<int>>& eyes, double ipd_mm) {
  const double ipd_px = (eyeCentre2d(lm, eyes[0]) - eyeCentre2d(lm, eyes[1])).norm();
  const double z0 = f * ipd_mm / std::max(ipd_px, 1.0);
  const int v = static_cast<int>(lm.size());
  Eigen::Matrix2Xd xy(2, v);
  for (int i = 0; i < v; ++i) xy.col(i) = (lm.points[i] - centre) / f * z0;
  const Eigen::Vector2d mid = xy.rowwise().mean();
  const Eigen::Matrix2Xd d = xy.colwise() - mid;
  const double a = 1.1 * std::max(d.row(0).cwiseAbs().maxCoeff(), 1e-3);
  const double b = 1.5 * std::max(d.row(1).cwiseAbs().maxCoeff(), 1e-3);
  const double depth = 0.9 * a;
  Points3 X(3, v);
  for (int i = 0; i < v; ++i) {
    const double q = 1 - std::pow(d(0, i) / a, 2) - std::pow(d(1, i) / b, 2);
    const double z = z0 + depth * (1 - std::sqrt(std::max(q, 0.0)));
    // On the first view's ray, so that view starts exact.
    X.col(i) << (lm.points[i] - centre) / f * z, z;
  }
  return X;
}

// Mean squared reprojection error of `shape` seen at pose q; infinite when a point is behind.
double poseError(const Points3& shape, const Landmarks2D& lm, double f,
                 const Eigen::Vector2d& centre, const Pose6& q) {
  const RigidTransform T = toRigid(q);
  const Camera camera = pinholeCamera(f, centre);
  double sum2 = 0;
  for (Eigen::Index i = 0; i < shape.cols(); ++i) {
    const Eigen::Vector3d Xc = T.apply(shape.col(i));
    if (Xc.z() <= 0) return std::numeric_limits<double>::infinity();
    sum2 += (projectPoint(camera, Xc) - lm.points[i]).squaredNorm();
  }
  return sum2 / shape.cols();
}

// Pose of `shape` (in the first view's camera frame) in a further view. Candidates: EPnP refined
// by OpenCV's iterative solver, SQPnP, and the iterative solver from the identity (the head
// turns by tens of degrees in front of one camera); the best reprojection wins.
Pose6 initialPose(const Points3& shape, const Landmarks2D& lm, double f,
                  const Eigen::Vector2d& centre) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (Eigen::Index i = 0; i < shape.cols(); ++i) {
    object.emplace_back(shape(0, i), shape(1, i), shape(2, i));
    image.emplace_back(lm.points[i].x(), lm.points[i].y());
  }
  const cv::Matx33d K(f, 0, centre.x(), 0, f, centre.y(), 0, 0, 1);
  std::vector<Pose6> candidates;
  auto attempt = [&](int method, bool guess, cv::Vec3d rvec, cv::Vec3d tvec, bool refine) {
    try {
      if (!cv::solvePnP(object, image, K, cv::noArray(), rvec, tvec, guess, method)) return;
      if (refine &&
          !cv::solvePnP(object, image, K, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE))
        return;
    } catch (const cv::Exception&) {
      return;  // a degenerate configuration for this solver; the others may still succeed
    }
    candidates.push_back({rvec[0], rvec[1], rvec[2], tvec[0], tvec[1], tvec[2]});
  };
  attempt(cv::SOLVEPNP_EPNP, false, {}, {}, true);
  attempt(cv::SOLVEPNP_SQPNP, false, {}, {}, false);
  attempt(cv::SOLVEPNP_ITERATIVE, true, {0, 0, 0}, {0, 0, 0}, false);
  double best = std::numeric_limits<double>::infinity();
  Pose6 pose{};
  for (const Pose6& q : candidates) {
    const double e = poseError(shape, lm, f, centre, q);
    if (e < best) {
      best = e;
      pose = q;
    }
  }
  if (!std::isfinite(best)) throw Error(lm.source, "could not pose this view (PnP)");
  return pose;
}

// Adds one subject's fixed (non-contour) observations and its scale gauge to `problem`.
void addSubject(ceres::Problem& problem, ceres::ParameterBlockOrdering& ordering,
                SubjectState& state, const MultiviewSubject& subject, double* f,
                const Eigen::Vector2d& centre, const std::vector<std::vector<int>>& eyes,
                const std::vector<bool>& contour, const MultiviewOptions& options) {
  const int v = static_cast<int>(state.X.cols());
  for (size_t k = 0; k < subject.views.size(); ++k) {
    for (int i = 0; i < v; ++i) {
      if (contour[i]) continue;
      auto* cost = new ceres::AutoDiffCostFunction<ViewResidual, 2, 1, 6, 3>(
          new ViewResidual(subject.views[k].points[i], centre));
      ceres::LossFunction* loss = nullptr;
      if (options.robust_scale_px > 0 && options.loss == MultiviewOptions::Loss::kCauchy)
        loss = new ceres::CauchyLoss(options.robust_scale_px);
      if (options.robust_scale_px > 0 && options.loss == MultiviewOptions::Loss::kHuber)
        loss = new ceres::HuberLoss(options.robust_scale_px);
      problem.AddResidualBlock(cost, loss, f, state.poses[k].data(), state.X.col(i).data());
    }
    ordering.AddElementToGroup(state.poses[k].data(), 1);
  }
  problem.SetParameterBlockConstant(state.poses[0].data());
  // Points are eliminated first (Schur), except the eye points, which the gauge ties together.
  std::vector<bool> is_eye(v, false);
  for (const auto& group : eyes)
    for (int i : group) is_eye[i] = true;
  for (int i = 0; i < v; ++i)
    if (!contour[i]) ordering.AddElementToGroup(state.X.col(i).data(), is_eye[i] ? 1 : 0);

  auto* gauge = new ceres::DynamicAutoDiffCostFunction<IpdResidual, 4>(
      new IpdResidual(static_cast<int>(eyes[0].size()), static_cast<int>(eyes[1].size()),
                      options.inter_pupillary_mm, 1.0));
  std::vector<double*> blocks;
  for (int e = 0; e < 2; ++e)
    for (int i : eyes[e]) {
      gauge->AddParameterBlock(3);
      blocks.push_back(state.X.col(i).data());
    }
  gauge->SetNumResiduals(1);
  problem.AddResidualBlock(gauge, nullptr, blocks);
}

// Contour points with the poses and f fixed: least squares over all views. A contour landmark
// slides between views, so a robust loss would keep only the (nearly coincident) frontal views
// and leave its depth undetermined; least squares places it on a compromise, and it cannot bend
// the poses that the fixed points determined.
void solveContour(SubjectState& state, const MultiviewSubject& subject, double f,
                  const Eigen::Vector2d& centre, const std::vector<bool>& contour,
                  int max_iterations) {
  ceres::Problem problem;
  bool any = false;
  for (size_t k = 0; k < subject.views.size(); ++k)
    for (Eigen::Index i = 0; i < state.X.cols(); ++i) {
      if (!contour[i]) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ViewResidual, 2, 1, 6, 3>(
                                   new ViewResidual(subject.views[k].points[i], centre)),
                               nullptr, &f, state.poses[k].data(), state.X.col(i).data());
      any = true;
    }
  if (!any) return;
  problem.SetParameterBlockConstant(&f);
  for (Pose6& q : state.poses) problem.SetParameterBlockConstant(q.data());
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_SCHUR;
  solver.max_num_iterations = max_iterations;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE)
    throw Error(subject.images[0], "contour triangulation failed: " + summary.message);
}

ceres::Solver::Summary solve(ceres::Problem& problem,
                             std::shared_ptr<ceres::ParameterBlockOrdering> ordering,
                             int max_iterations) {
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::SPARSE_SCHUR;
  solver.linear_solver_ordering = std::move(ordering);
  solver.max_num_iterations = max_iterations;
  // The landmarks are good to pixels: relative cost changes of 1e-10 are far below meaning.
  solver.function_tolerance = 1e-10;
  solver.gradient_tolerance = 1e-10;
  solver.parameter_tolerance = 1e-10;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE || summary.iterations.empty())
    throw Error("multiview bundle adjustment failed: " + summary.message);
  return summary;
}

std::vector<std::vector<int>> eyeGroupsFor(const std::vector<MultiviewSubject>& subjects,
                                           const MultiviewOptions& options, int v) {
  std::vector<std::vector<int>> eyes = options.eye_groups;
  const std::string scheme = options.scheme.empty() ? subjects[0].views[0].scheme : options.scheme;
  if (eyes.empty()) eyes = eyeLandmarkGroups(scheme, v);
  if (eyes.size() != 2)
    throw Error(subjects[0].views[0].source,
                "the eye landmarks of scheme '" + scheme +
                    "' are unknown, so the inter-pupillary scale prior cannot be applied "
                    "(give MultiviewOptions::eye_groups)");
  for (const auto& group : eyes) {
    if (group.empty()) throw Error("multiview: an empty eye landmark group");
    for (int i : group)
      if (i < 0 || i >= v)
        throw Error("multiview: eye landmark " + std::to_string(i) + " outside 0.." +
                    std::to_string(v - 1));
  }
  return eyes;
}

std::vector<bool> contourFor(const std::vector<MultiviewSubject>& subjects,
                             const MultiviewOptions& options, int v,
                             const std::vector<std::vector<int>>& eyes) {
  const std::string scheme = options.scheme.empty() ? subjects[0].views[0].scheme : options.scheme;
  std::vector<bool> contour = contourLandmarks(scheme, v);
  if (options.contour_landmarks) {
    contour.assign(v, false);
    for (int i : *options.contour_landmarks) {
      if (i < 0 || i >= v)
        throw Error("multiview: contour landmark " + std::to_string(i) + " outside 0.." +
                    std::to_string(v - 1));
      contour[i] = true;
    }
  }
  for (const auto& group : eyes)
    for (int i : group)
      if (contour[i])
        throw Error("multiview: landmark " + std::to_string(i) + " is both eye and contour");
  int fixed = 0;
  for (bool c : contour) fixed += !c;
  if (fixed < 6) throw Error("multiview: fewer than 6 non-contour landmarks");
  return contour;
}

// NN-K then anything (gender letter): the person and view numbers.
const std::regex& personViewPattern() {
  static const std::regex pattern(R"(^(\d+)-(\d+)(.*)$)");
  return pattern;
}

// Every subject seen in two views or more, of one image size, with one landmark count.
void checkSubjects(const std::vector<MultiviewSubject>& subjects, const MultiviewOptions& options) {
  if (subjects.empty()) throw Error("multiview: no subjects");
  const MultiviewSubject& first = subjects[0];
  if (first.views.empty()) throw Error("multiview: subject '" + first.name + "' has no views");
  const int v = static_cast<int>(first.views[0].size());
  const int width = first.width, height = first.height;
  for (const MultiviewSubject& s : subjects) {
    const std::string where = s.images.empty() ? "subject " + s.name : s.images[0];
    if (s.views.size() < 2) throw Error(where, "a subject needs at least two views");
    if (s.width != width || s.height != height || width <= 0 || height <= 0)
      throw Error(where, "image size " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                             " (all subjects share one camera, " + std::to_string(width) + "x" +
                             std::to_string(height) + ")");
    for (const Landmarks2D& lm : s.views)
      if (static_cast<int>(lm.size()) != v)
        throw Error(lm.source.empty() ? where : lm.source,
                    std::to_string(lm.size()) + " landmarks, expected " + std::to_string(v));
  }
  if (!(options.inter_pupillary_mm > 0)) throw Error("multiview: inter_pupillary_mm must be > 0");
  if (options.focal_px && !(*options.focal_px > 0))
    throw Error("multiview: the focal length must be > 0");
}

// The reconstruction's outcome: the camera, each subject's shape and view poses, and the
// reprojection RMS per view, per subject and over all.
MultiviewResult resultOf(const std::vector<MultiviewSubject>& subjects,
                         const std::vector<SubjectState>& states, double f,
                         const Eigen::Vector2d& centre, const std::vector<std::vector<int>>& eyes) {
  const int v = static_cast<int>(subjects[0].views[0].size());
  MultiviewResult result;
  result.focal_px = f;
  result.camera = pinholeCamera(f, centre);
  result.camera.D = Eigen::VectorXd::Zero(5);  // as calibration files hold it
  result.camera.width = subjects[0].width;
  result.camera.height = subjects[0].height;
  double total2 = 0;
  long total_count = 0;
  for (size_t s = 0; s < subjects.size(); ++s) {
    const SubjectState& state = states[s];
    std::vector<RigidTransform> poses;
    std::vector<double> view_rms;
    double subject2 = 0;
    for (size_t k = 0; k < state.poses.size(); ++k) {
      poses.push_back(toRigid(state.poses[k]));
      double view2 = 0;
      for (int i = 0; i < v; ++i) {
        const Eigen::Vector3d Xc = poses.back().apply(state.X.col(i));
        const Eigen::Vector2d pixel = f * Xc.head<2>() / Xc.z() + centre;
        view2 += Xc.z() > 0 ? (pixel - subjects[s].views[k].points[i]).squaredNorm()
                            : std::numeric_limits<double>::infinity();
      }
      view_rms.push_back(std::sqrt(view2 / v));
      subject2 += view2;
    }
    total2 += subject2;
    total_count += v * static_cast<long>(state.poses.size());
    result.shapes.push_back(state.X);
    result.view_poses.push_back(std::move(poses));
    result.view_rms_px.push_back(std::move(view_rms));
    result.subject_rms_px.push_back(std::sqrt(subject2 / (v * state.poses.size())));
    result.mean_ipd_mm +=
        (eyeCentre(state.X, eyes[0]) - eyeCentre(state.X, eyes[1])).norm() / subjects.size();
  }
  result.rms_px = std::sqrt(total2 / total_count);
  return result;
}

}  // namespace

std::string multiviewPersonOf(const std::string& image) {
  const std::string stem = fs::path(image).stem().string();
  std::smatch m;
  return std::regex_match(stem, m, personViewPattern()) ? m[1].str() : "";
}

int multiviewViewOf(const std::string& image) {
  const std::string stem = fs::path(image).stem().string();
  std::smatch m;
  return std::regex_match(stem, m, personViewPattern()) ? std::stoi(m[2].str()) : -1;
}

std::vector<MultiviewSubject> collectMultiviewSubjects(const std::string& dir,
                                                       const std::vector<int>& views) {
  if (views.empty()) throw Error(dir, "no views asked for");
  for (size_t a = 0; a < views.size(); ++a)
    for (size_t b = a + 1; b < views.size(); ++b)
      if (views[a] == views[b])
        throw Error(dir, "view " + std::to_string(views[a]) + " asked twice");
  std::map<int, std::map<int, std::string>> found;  // person -> view -> image
  std::map<int, std::string> person_label;
  for (const std::string& image : listImages(dir)) {
    const std::string stem = fs::path(image).stem().string();
    std::smatch m;
    if (!std::regex_match(stem, m, personViewPattern())) continue;
    const int person = std::stoi(m[1].str()), view = std::stoi(m[2].str());
    person_label.emplace(person, m[1].str());
    auto [it, inserted] = found[person].emplace(view, image);
    if (!inserted)
      throw Error(image, "a second image of person " + m[1].str() + " view " +
                             std::to_string(view) + " (first: " + it->second + ")");
  }
  if (found.empty()) throw Error(dir, "no images named NN-K* (person-view, e.g. 01-3m.jpg)");

  std::vector<MultiviewSubject> subjects;
  int count = -1;
  std::string count_source;
  for (const auto& [person, images] : found) {
    MultiviewSubject subject;
    subject.name = person_label[person];
    for (int view : views) {
      const auto it = images.find(view);
      if (it == images.end())
        throw Error(dir, "person " + subject.name + " has no view " + std::to_string(view) +
                             " (expected an image " + subject.name + "-" + std::to_string(view) +
                             "*, e.g. .jpg or .png)");
      const std::string& image = it->second;
      const std::optional<std::string> lm_path = findLandmarkFile(image);
      if (!lm_path) throw Error(image, "no landmark file beside it (.pts .json .dat .asf)");
      Landmarks2D lm = readLandmarks(*lm_path);
      if (count < 0) {
        count = static_cast<int>(lm.size());
        count_source = *lm_path;
      } else if (static_cast<int>(lm.size()) != count) {
        throw Error(*lm_path, std::to_string(lm.size()) + " landmarks where " + count_source +
                                  " has " + std::to_string(count));
      }
      const cv::Mat pixels = readImageFile(image, ImageMode::kGrey);
      if (subject.width == 0) {
        subject.width = pixels.cols;
        subject.height = pixels.rows;
      } else if (pixels.cols != subject.width || pixels.rows != subject.height) {
        throw Error(image, "image size differs from " + subject.images[0]);
      }
      subject.images.push_back(image);
      subject.views.push_back(std::move(lm));
    }
    subjects.push_back(std::move(subject));
  }
  return subjects;
}

MultiviewResult reconstructMultiview(const std::vector<MultiviewSubject>& subjects,
                                     const MultiviewOptions& options) {
  checkSubjects(subjects, options);
  const MultiviewSubject& first = subjects[0];
  const int v = static_cast<int>(first.views[0].size());
  const int width = first.width, height = first.height;
  const std::vector<std::vector<int>> eyes = eyeGroupsFor(subjects, options, v);
  const std::vector<bool> contour = contourFor(subjects, options, v, eyes);

  // Principal point at the image centre; pixel (0,0) is the centre of the top-left pixel.
  const Eigen::Vector2d centre((width - 1) / 2.0, (height - 1) / 2.0);
  const double f_start = options.focal_px               ? *options.focal_px
                         : options.initial_focal_px > 0 ? options.initial_focal_px
                                                        : 1.2 * std::max(width, height);
  double f = f_start;

  // Per subject: generic start, PnP poses, adjustment at the fixed focal guess.
  std::vector<SubjectState> states(subjects.size());
  int iterations = 0;
  bool converged = true;
  for (size_t s = 0; s < subjects.size(); ++s) {
    SubjectState& state = states[s];
    state.X = initialShape(subjects[s].views[0], f, centre, eyes, options.inter_pupillary_mm);
    state.poses.assign(subjects[s].views.size(), Pose6{0, 0, 0, 0, 0, 0});
    for (size_t k = 1; k < subjects[s].views.size(); ++k)
      state.poses[k] = initialPose(state.X, subjects[s].views[k], f, centre);
    ceres::Problem problem;
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    addSubject(problem, *ordering, state, subjects[s], &f, centre, eyes, contour, options);
    problem.SetParameterBlockConstant(&f);
    ordering->AddElementToGroup(&f, 1);
    const ceres::Solver::Summary summary = solve(problem, ordering, options.max_iterations);
    iterations = std::max(iterations, static_cast<int>(summary.iterations.size()) - 1);
    converged = converged && summary.termination_type == ceres::CONVERGENCE;
  }

  // All subjects together with the shared focal length free.
  if (!options.focal_px) {
    ceres::Problem problem;
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (size_t s = 0; s < subjects.size(); ++s)
      addSubject(problem, *ordering, states[s], subjects[s], &f, centre, eyes, contour, options);
    ordering->AddElementToGroup(&f, 1);
    // Keeps f physical should the data not constrain it.
    problem.SetParameterLowerBound(&f, 0, 0.05 * std::max(width, height));
    const ceres::Solver::Summary summary = solve(problem, ordering, options.max_iterations);
    iterations = static_cast<int>(summary.iterations.size()) - 1;
    converged = summary.termination_type == ceres::CONVERGENCE;
  }

  for (size_t s = 0; s < subjects.size(); ++s)
    solveContour(states[s], subjects[s], f, centre, contour, options.max_iterations);

  // The gauge exactly: each subject's IPD at the prior (the solve leaves it within rounding).
  std::vector<double> depth(subjects.size());
  for (size_t s = 0; s < subjects.size(); ++s) {
    const double ipd = (eyeCentre(states[s].X, eyes[0]) - eyeCentre(states[s].X, eyes[1])).norm();
    scaleSubject(states[s], options.inter_pupillary_mm / ipd);
    depth[s] = states[s].X.row(2).mean();
  }
  if (options.equal_subject_distance) {
    // Same true distance D for all: subject s scales by D / depth_s; D makes the mean IPD right.
    double inverse_mean = 0;
    for (double z : depth) inverse_mean += 1 / z / depth.size();
    for (size_t s = 0; s < subjects.size(); ++s)
      scaleSubject(states[s], 1 / inverse_mean / depth[s]);
  }

  MultiviewResult result = resultOf(subjects, states, f, centre, eyes);
  result.iterations = iterations;
  result.converged = converged;
  return result;
}

}  // namespace aam25d
