#include "calib/rig_calibration.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "common/error.h"
#include "common/projection.h"

namespace aam25d {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Two estimates of one relative rotation further apart than this disagree: mono poses are good to
// a degree or two, while a reversed corner order is off by 180 degrees.
constexpr double kConsistentDeg = 15.0;

std::string folderOf(const std::string& path) {
  std::string parent = std::filesystem::path(path).parent_path().string();
  return parent.empty() ? "." : parent;
}

std::string listFiles(const std::vector<std::string>& files, size_t max_shown = 4) {
  std::ostringstream out;
  for (size_t i = 0; i < files.size() && i < max_shown; ++i)
    out << (i ? ", '" : "'") << files[i] << "'";
  if (files.size() > max_shown) out << " and " << files.size() - max_shown << " more";
  return out.str();
}

struct Pose {  // x_dst = R x_src + t
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d t;
  Pose inverse() const { return {R.t(), -(R.t() * t)}; }
  Pose operator*(const Pose& o) const { return {R * o.R, R * o.t + t}; }
};

Pose poseFromRvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  Pose p;
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  R.convertTo(R, CV_64F);
  p.R = cv::Matx33d(R);
  cv::Mat t;
  tvec.convertTo(t, CV_64F);
  p.t = cv::Vec3d(t.reshape(1, 3));
  return p;
}

double rotationAngleDeg(const cv::Matx33d& A, const cv::Matx33d& B) {
  cv::Matx33d D = A * B.t();
  double c = std::clamp((cv::trace(D) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / CV_PI;
}

// Board pose when the detector listed the corners in reverse (the 180-degree ambiguity of the
// pattern): object point k is then the physical corner N-1-k, i.e. X = o - p_k.
Pose reversedBoardPose(const Pose& board_in_cam, cv::Size board, double square) {
  cv::Vec3d o((board.width - 1) * square, (board.height - 1) * square, 0);
  Pose flip{cv::Matx33d(-1, 0, 0, 0, -1, 0, 0, 0, 1), o};
  return board_in_cam * flip;
}

// Reprojection of one board corner: board frame -> camera 1 (board pose) -> camera c (rig pose)
// -> pixel. Blocks: intrinsics (fx, fy, cx, cy), distortion (k1 k2 p1 p2 k3), rig pose and board
// pose (angle-axis, translation).
struct CornerResidual {
  CornerResidual(const cv::Point3f& X, const cv::Point2f& uv, double fy_over_fx)
      : X_(X), uv_(uv), fy_over_fx_(fy_over_fx) {}

  template <typename T>
  bool operator()(const T* intr, const T* dist, const T* rig, const T* board, T* res) const {
    const T p[3] = {T(X_.x), T(X_.y), T(X_.z)};
    T q[3], r[3];
    ceres::AngleAxisRotatePoint(board, p, q);
    for (int i = 0; i < 3; ++i) q[i] += board[3 + i];
    ceres::AngleAxisRotatePoint(rig, q, r);
    for (int i = 0; i < 3; ++i) r[i] += rig[3 + i];
    // The camera model (common/projection.h) with k4..k6 = 0 and no skew, as calibrated.
    const T d[kDistortionCoefficients] = {dist[0], dist[1], dist[2], dist[3],
                                          dist[4], T(0),    T(0),    T(0)};
    const T fy = fy_over_fx_ > 0 ? intr[0] * T(fy_over_fx_) : intr[1];
    const T intrinsics[5] = {intr[0], fy, intr[2], intr[3], T(0)};
    T pixel[2];
    imgFromCamT(intrinsics, d, r, pixel);
    res[0] = pixel[0] - T(uv_.x);
    res[1] = pixel[1] - T(uv_.y);
    return true;
  }

  cv::Point3f X_;
  cv::Point2f uv_;
  double fy_over_fx_;  // > 0: aspect ratio held fixed
};

std::array<double, 6> toBlock(const Pose& p) {
  cv::Vec3d rvec;
  cv::Rodrigues(cv::Mat(p.R), rvec);
  return {rvec[0], rvec[1], rvec[2], p.t[0], p.t[1], p.t[2]};
}

Pose fromBlock(const std::array<double, 6>& b) {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(b[0], b[1], b[2]), R);
  return {R, cv::Vec3d(b[3], b[4], b[5])};
}

struct CameraState {
  cv::Mat K, D;                 // CV_64F, 3x3 and 1x5
  std::vector<Pose> mono_pose;  // per frame, board in camera (valid where mono_used)
  std::vector<bool> mono_used;
};

std::vector<std::string> filesOf(const std::vector<std::vector<std::string>>* frames, size_t f) {
  if (!frames || f >= frames->size()) return {};
  std::vector<std::string> out;
  for (const std::string& s : (*frames)[f])
    if (!s.empty()) out.push_back(s);
  return out;
}

std::string fileOf(const std::vector<std::vector<std::string>>* frames, size_t f, size_t c) {
  if (!frames || f >= frames->size() || c >= (*frames)[f].size()) return "";
  return (*frames)[f][c];
}

}  // namespace

BoardDetections detectBoards(const std::vector<std::vector<std::string>>& frames,
                             const CalibrationParams& params, CalibrationReport* report) {
  if (frames.empty()) throw Error("no frames were given to calibrate from");
  size_t num_cameras = 0;
  for (const auto& f : frames) num_cameras = std::max(num_cameras, f.size());
  BoardDetections det;
  det.corners.assign(frames.size(), std::vector<std::vector<cv::Point2f>>(num_cameras));
  det.image_sizes.assign(num_cameras, cv::Size());
  std::vector<std::string> first_of_camera(num_cameras);
  std::vector<std::string> all_files, unreadable;
  std::vector<std::vector<std::string>> camera_files(num_cameras), camera_unreadable(num_cameras);
  size_t found_any = 0;
  for (size_t f = 0; f < frames.size(); ++f) {
    for (size_t c = 0; c < frames[f].size(); ++c) {
      const std::string& path = frames[f][c];
      if (path.empty()) continue;
      all_files.push_back(path);
      camera_files[c].push_back(path);
      cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
      if (image.empty()) {
        unreadable.push_back(path);
        camera_unreadable[c].push_back(path);
        if (report)
          report->skipped.push_back({f, static_cast<int>(c), {path}, "cannot read image"});
        continue;
      }
      if (det.image_sizes[c].area() == 0) {
        det.image_sizes[c] = image.size();
        first_of_camera[c] = path;
      } else if (image.size() != det.image_sizes[c]) {
        std::ostringstream msg;
        msg << "image is " << image.cols << "x" << image.rows << " but '" << first_of_camera[c]
            << "' of the same camera is " << det.image_sizes[c].width << "x"
            << det.image_sizes[c].height;
        throw Error(path, msg.str());
      }
      auto corners = detectChessboard(image, params.board, params.detect);
      if (corners) {
        det.corners[f][c] = std::move(*corners);
        ++found_any;
      } else if (report) {
        std::ostringstream msg;
        msg << "no " << params.board.width << "x" << params.board.height << " chessboard found";
        report->skipped.push_back({f, static_cast<int>(c), {path}, msg.str()});
      }
    }
  }
  if (all_files.empty()) throw Error("no image files were given to calibrate from");
  if (unreadable.size() == all_files.size()) {
    throw Error("none of the " + std::to_string(all_files.size()) +
                " images could be read: " + listFiles(unreadable));
  }
  for (size_t c = 0; c < num_cameras; ++c)  // else "the chessboard was found in 0 images"
    if (!camera_files[c].empty() && camera_unreadable[c].size() == camera_files[c].size())
      throw Error("none of the " + std::to_string(camera_files[c].size()) + " images of camera " +
                  std::to_string(c + 1) + " could be read: " + listFiles(camera_unreadable[c]));
  if (found_any == 0) {
    std::ostringstream msg;
    msg << "no " << params.board.width << "x" << params.board.height
        << " chessboard (inner corners) found in any of the " << all_files.size()
        << " images: " << listFiles(all_files);
    throw Error(msg.str());
  }
  return det;
}

namespace {

// One calibration's inputs and what its steps build, in the order they build it.
struct RigCalibrationRun {
  const BoardDetections& det;
  const CalibrationParams& params;
  const std::vector<std::string>& camera_labels;
  const std::vector<std::vector<std::string>>* frames;
  CalibrationReport& rep;
  size_t num_frames, num_cameras, n_corners;
  int min_views;
  std::vector<cv::Point3f> object;
  std::vector<CameraState> cams;  // step 1
  // Corner lists as used from step 2 on: some may be reversed to agree with camera 1.
  std::vector<std::vector<std::vector<cv::Point2f>>> corners;
  std::vector<Pose> rig;  // step 2: camera c relative to camera 1
  // Step 3: the refinement's parameter blocks and which observations it uses.
  std::vector<std::array<double, 4>> intr;
  std::vector<std::array<double, 5>> dist;
  std::vector<std::array<double, 6>> rig_block;
  std::vector<double> fy_over_fx;
  std::vector<std::array<double, 6>> board;
  std::vector<std::vector<bool>> observed;
  std::vector<bool> frame_used;

  RigCalibrationRun(const BoardDetections& d, const CalibrationParams& p,
                    const std::vector<std::string>& labels,
                    const std::vector<std::vector<std::string>>* f, CalibrationReport& r)
      : det(d), params(p), camera_labels(labels), frames(f), rep(r) {
    num_frames = det.corners.size();
    num_cameras = det.image_sizes.size();
    min_views = std::max(1, params.min_views);
    n_corners = static_cast<size_t>(params.board.area());
    object = chessboardObjectPoints(params.board, params.square_mm);
    cams.resize(num_cameras);
    corners = det.corners;
    rig.resize(num_cameras);
    intr.resize(num_cameras);
    dist.resize(num_cameras);
    rig_block.resize(num_cameras);
    fy_over_fx.assign(num_cameras, 0.0);
    board.resize(num_frames);
    observed.assign(num_frames, std::vector<bool>(num_cameras, false));
    frame_used.assign(num_frames, false);
  }
  std::string label(size_t c) const {
    return c < camera_labels.size() ? camera_labels[c] : "camera " + std::to_string(c + 1);
  }
  bool has(size_t f, size_t c) const {
    return c < det.corners[f].size() && det.corners[f][c].size() == n_corners;
  }
};

// 1. Each camera alone (OpenCV's calibrateCamera): intrinsics and a board pose per frame.
void calibrateEachCamera(RigCalibrationRun& run) {
  const size_t num_frames = run.num_frames, num_cameras = run.num_cameras;
  const int min_views = run.min_views;
  const CalibrationParams& params = run.params;
  const BoardDetections& det = run.det;
  CalibrationReport& rep = run.rep;
  std::vector<CameraState>& cams = run.cams;
  const std::vector<cv::Point3f>& object = run.object;
  auto has = [&](size_t f, size_t c) { return run.has(f, c); };
  auto label = [&](size_t c) { return run.label(c); };
  rep.mono_rms.assign(num_cameras, kNaN);
  rep.mono_views.assign(num_cameras, 0);
  for (size_t c = 0; c < num_cameras; ++c) {
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img;
    std::vector<size_t> used;
    for (size_t f = 0; f < num_frames; ++f) {
      if (!has(f, c)) continue;
      obj.push_back(object);
      img.push_back(det.corners[f][c]);
      used.push_back(f);
    }
    if (static_cast<int>(used.size()) < min_views) {
      throw Error(label(c), "the chessboard was found in only " + std::to_string(used.size()) +
                                " image(s) of this camera; at least " + std::to_string(min_views) +
                                " are needed");
    }
    int flags = 0;
    if (params.fix_k3) flags |= cv::CALIB_FIX_K3;
    if (params.fix_aspect) flags |= cv::CALIB_FIX_ASPECT_RATIO;
    if (params.zero_tangent) flags |= cv::CALIB_ZERO_TANGENT_DIST;
    cv::Mat K = cv::Mat::eye(3, 3, CV_64F), D = cv::Mat::zeros(1, 5, CV_64F);
    std::vector<cv::Mat> rvecs, tvecs;
    double rms = cv::calibrateCamera(obj, img, det.image_sizes[c], K, D, rvecs, tvecs, flags);
    if (!std::isfinite(rms) || !cv::checkRange(K) || !cv::checkRange(D))
      throw Error(label(c), "single-camera calibration failed (non-finite result)");
    cams[c].K = K;
    cams[c].D = D.reshape(1, 1).colRange(0, 5).clone();
    cams[c].mono_pose.assign(num_frames, Pose());
    cams[c].mono_used.assign(num_frames, false);
    for (size_t i = 0; i < used.size(); ++i) {
      cams[c].mono_pose[used[i]] = poseFromRvec(rvecs[i], tvecs[i]);
      cams[c].mono_used[used[i]] = true;
    }
    rep.mono_rms[c] = rms;
    rep.mono_views[c] = static_cast<int>(used.size());
  }
}

// 2. Each camera against camera 1 (stereoCalibrate with the intrinsics fixed), on the frames
// both saw whose relative pose agrees with the majority; a board seen with its corners in the
// other order is turned round.
void calibrateAgainstCameraOne(RigCalibrationRun& run) {
  const size_t num_frames = run.num_frames, num_cameras = run.num_cameras;
  const int min_views = run.min_views;
  const CalibrationParams& params = run.params;
  const BoardDetections& det = run.det;
  const std::vector<std::vector<std::string>>* frames = run.frames;
  CalibrationReport& rep = run.rep;
  std::vector<CameraState>& cams = run.cams;
  const std::vector<cv::Point3f>& object = run.object;
  std::vector<std::vector<std::vector<cv::Point2f>>>& corners = run.corners;
  std::vector<Pose>& rig = run.rig;
  auto has = [&](size_t f, size_t c) { return run.has(f, c); };
  auto label = [&](size_t c) { return run.label(c); };
  rep.stereo_rms.assign(num_cameras, 0.0);
  rep.stereo_views.assign(num_cameras, 0);
  rep.baselines_mm.assign(num_cameras, 0.0);
  for (size_t c = 1; c < num_cameras; ++c) {
    std::vector<size_t> shared;
    for (size_t f = 0; f < num_frames; ++f) {
      if (has(f, 0) && has(f, c)) {
        shared.push_back(f);
      } else if (has(f, 0) != has(f, c)) {
        const size_t missing = has(f, 0) ? c : 0;
        std::vector<std::string> files;
        for (size_t k : {size_t{0}, c})
          if (!fileOf(frames, f, k).empty()) files.push_back(fileOf(frames, f, k));
        std::string where =
            fileOf(frames, f, missing).empty() ? label(missing) : fileOf(frames, f, missing);
        rep.skipped.push_back({f, static_cast<int>(c), files,
                               "pair with camera 1 skipped: board not found in '" + where + "'"});
      }
    }
    // Relative pose per shared frame, with camera c's corners as found and reversed.
    std::vector<Pose> as_found, reversed;
    for (size_t f : shared) {
      const Pose& b1 = cams[0].mono_pose[f];
      const Pose& bc = cams[c].mono_pose[f];
      as_found.push_back(bc * b1.inverse());
      reversed.push_back(reversedBoardPose(bc, params.board, params.square_mm) * b1.inverse());
    }
    size_t best = 0;
    int best_votes = -1;
    for (size_t i = 0; i < shared.size(); ++i) {
      int votes = 0;
      for (size_t j = 0; j < shared.size(); ++j) {
        if (rotationAngleDeg(as_found[i].R, as_found[j].R) < kConsistentDeg ||
            rotationAngleDeg(as_found[i].R, reversed[j].R) < kConsistentDeg)
          ++votes;
      }
      if (votes > best_votes) best_votes = votes, best = i;
    }
    std::vector<size_t> usable;
    for (size_t j = 0; j < shared.size(); ++j) {
      const size_t f = shared[j];
      const double a = rotationAngleDeg(as_found[best].R, as_found[j].R);
      const double b = rotationAngleDeg(as_found[best].R, reversed[j].R);
      if (a < kConsistentDeg) {
        usable.push_back(f);
      } else if (b < kConsistentDeg) {
        std::reverse(corners[f][c].begin(), corners[f][c].end());
        cams[c].mono_pose[f] =
            reversedBoardPose(cams[c].mono_pose[f], params.board, params.square_mm);
        rep.warnings.push_back("'" + fileOf(frames, f, c) +
                               "': corner order reversed to match camera 1");
        usable.push_back(f);
      } else {
        std::ostringstream msg;
        msg << "pair with camera 1 skipped: relative pose disagrees with the other frames by "
            << std::lround(std::min(a, b)) << " degrees";
        rep.skipped.push_back({f, static_cast<int>(c), filesOf(frames, f), msg.str()});
      }
    }
    if (static_cast<int>(usable.size()) < min_views) {
      throw Error(label(c), "only " + std::to_string(usable.size()) +
                                " frame(s) where the chessboard is found both here and in '" +
                                label(0) + "'; at least " + std::to_string(min_views) +
                                " are needed");
    }
    std::vector<std::vector<cv::Point3f>> obj(usable.size(), object);
    std::vector<std::vector<cv::Point2f>> img1, imgc;
    for (size_t f : usable) {
      img1.push_back(corners[f][0]);
      imgc.push_back(corners[f][c]);
    }
    cv::Mat R, T, E, F;
    cv::Mat K1 = cams[0].K.clone(), D1 = cams[0].D.clone();
    cv::Mat Kc = cams[c].K.clone(), Dc = cams[c].D.clone();
    double rms = cv::stereoCalibrate(
        obj, img1, imgc, K1, D1, Kc, Dc, det.image_sizes[0], R, T, E, F, cv::CALIB_FIX_INTRINSIC,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-8));
    if (!std::isfinite(rms) || !cv::checkRange(R) || !cv::checkRange(T))
      throw Error(label(c), "stereo calibration with camera 1 failed (non-finite result)");
    rig[c] = poseFromRvec(
        [&] {
          cv::Mat rv;
          cv::Rodrigues(R, rv);
          return rv;
        }(),
        T);
    rep.stereo_rms[c] = rms;
    rep.stereo_views[c] = static_cast<int>(usable.size());
  }
}

// 3a. The refinement's start: the blocks from steps 1 and 2. Board poses live in camera 1's
// frame; frames camera 1 missed start from the first camera that saw them. Observations that
// disagree with the rig are dropped.
void startJointRefinement(RigCalibrationRun& run) {
  const size_t num_frames = run.num_frames, num_cameras = run.num_cameras;
  const CalibrationParams& params = run.params;
  const std::vector<std::vector<std::string>>* frames = run.frames;
  CalibrationReport& rep = run.rep;
  const std::vector<CameraState>& cams = run.cams;
  std::vector<std::vector<std::vector<cv::Point2f>>>& corners = run.corners;
  const std::vector<Pose>& rig = run.rig;
  std::vector<std::array<double, 4>>& intr = run.intr;
  std::vector<std::array<double, 5>>& dist = run.dist;
  std::vector<std::array<double, 6>>& rig_block = run.rig_block;
  std::vector<double>& fy_over_fx = run.fy_over_fx;
  std::vector<std::array<double, 6>>& board = run.board;
  std::vector<std::vector<bool>>& observed = run.observed;
  std::vector<bool>& frame_used = run.frame_used;
  auto has = [&](size_t f, size_t c) { return run.has(f, c); };
  for (size_t c = 0; c < num_cameras; ++c) {
    const cv::Mat& K = cams[c].K;
    intr[c] = {K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2)};
    for (int i = 0; i < 5; ++i) dist[c][i] = cams[c].D.at<double>(0, i);
    rig_block[c] = toBlock(rig[c]);
    if (params.fix_aspect) fy_over_fx[c] = intr[c][1] / intr[c][0];
  }
  for (size_t f = 0; f < num_frames; ++f) {
    size_t first = num_cameras;
    for (size_t c = 0; c < num_cameras && first == num_cameras; ++c)
      if (has(f, c) && cams[c].mono_used[f]) first = c;
    if (first == num_cameras) continue;
    const Pose b1 = rig[first].inverse() * cams[first].mono_pose[f];
    board[f] = toBlock(b1);
    frame_used[f] = true;
    for (size_t c = 0; c < num_cameras; ++c) {
      if (!has(f, c)) continue;
      if (c == first) {
        observed[f][c] = true;
        continue;
      }
      const Pose predicted = rig[c] * b1;
      const double a = rotationAngleDeg(predicted.R, cams[c].mono_pose[f].R);
      const Pose rev = reversedBoardPose(cams[c].mono_pose[f], params.board, params.square_mm);
      const double b = rotationAngleDeg(predicted.R, rev.R);
      if (a < kConsistentDeg) {
        observed[f][c] = true;
      } else if (b < kConsistentDeg) {
        std::reverse(corners[f][c].begin(), corners[f][c].end());
        observed[f][c] = true;
      } else {
        rep.skipped.push_back({f,
                               static_cast<int>(c),
                               {fileOf(frames, f, c)},
                               "board pose disagrees with the rig; left out of the refinement"});
      }
    }
  }
}

// 3b. Joint refinement of every camera, the rig and the board poses (Ceres); a failed solve
// keeps the stereo calibration.
void refineJointly(RigCalibrationRun& run) {
  const size_t num_frames = run.num_frames, num_cameras = run.num_cameras,
               n_corners = run.n_corners;
  const CalibrationParams& params = run.params;
  CalibrationReport& rep = run.rep;
  const std::vector<cv::Point3f>& object = run.object;
  const std::vector<std::vector<std::vector<cv::Point2f>>>& corners = run.corners;
  std::vector<std::array<double, 4>>& intr = run.intr;
  std::vector<std::array<double, 5>>& dist = run.dist;
  std::vector<std::array<double, 6>>& rig_block = run.rig_block;
  const std::vector<double>& fy_over_fx = run.fy_over_fx;
  std::vector<std::array<double, 6>>& board = run.board;
  const std::vector<std::vector<bool>>& observed = run.observed;
  const std::vector<bool>& frame_used = run.frame_used;
  ceres::Problem problem;
  for (size_t f = 0; f < num_frames; ++f) {
    if (!frame_used[f]) continue;
    for (size_t c = 0; c < num_cameras; ++c) {
      if (!observed[f][c]) continue;
      for (size_t k = 0; k < n_corners; ++k) {
        auto* cost = new ceres::AutoDiffCostFunction<CornerResidual, 2, 4, 5, 6, 6>(
            new CornerResidual(object[k], corners[f][c][k], fy_over_fx[c]));
        problem.AddResidualBlock(cost, nullptr, intr[c].data(), dist[c].data(), rig_block[c].data(),
                                 board[f].data());
      }
    }
  }
  std::vector<int> fixed_dist;
  if (params.zero_tangent) {
    fixed_dist.push_back(2);
    fixed_dist.push_back(3);
  }
  if (params.fix_k3) fixed_dist.push_back(4);
  if (problem.HasParameterBlock(rig_block[0].data()))
    problem.SetParameterBlockConstant(rig_block[0].data());  // camera 1 is the reference
  for (size_t c = 0; c < num_cameras; ++c) {
    if (!problem.HasParameterBlock(intr[c].data())) continue;
    if (!params.joint_refinement) {
      problem.SetParameterBlockConstant(intr[c].data());
      problem.SetParameterBlockConstant(dist[c].data());
      problem.SetParameterBlockConstant(rig_block[c].data());
      continue;
    }
    if (params.fix_aspect) problem.SetManifold(intr[c].data(), new ceres::SubsetManifold(4, {1}));
    if (!fixed_dist.empty())
      problem.SetManifold(dist[c].data(), new ceres::SubsetManifold(5, fixed_dist));
  }
  const auto saved_intr = intr;
  const auto saved_dist = dist;
  const auto saved_rig = rig_block;
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-10;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  bool finite = std::isfinite(summary.final_cost);
  for (size_t c = 0; c < num_cameras; ++c) {
    for (double v : intr[c]) finite = finite && std::isfinite(v);
    for (double v : dist[c]) finite = finite && std::isfinite(v);
    for (double v : rig_block[c]) finite = finite && std::isfinite(v);
  }
  if (!summary.IsSolutionUsable() || !finite) {
    rep.warnings.push_back("joint refinement failed (" + summary.message +
                           "); keeping the stereo calibration");
    intr = saved_intr;
    dist = saved_dist;
    rig_block = saved_rig;
  } else {
    rep.refined = params.joint_refinement;
  }
  if (params.fix_aspect)
    for (size_t c = 0; c < num_cameras; ++c) intr[c][1] = intr[c][0] * fy_over_fx[c];
}

// 4. Final residuals: per view, per camera and overall.
void finalResiduals(RigCalibrationRun& run) {
  const size_t num_frames = run.num_frames, num_cameras = run.num_cameras,
               n_corners = run.n_corners;
  const CalibrationParams& params = run.params;
  CalibrationReport& rep = run.rep;
  const std::vector<cv::Point3f>& object = run.object;
  const std::vector<std::vector<std::vector<cv::Point2f>>>& corners = run.corners;
  const std::vector<std::array<double, 4>>& intr = run.intr;
  const std::vector<std::array<double, 5>>& dist = run.dist;
  const std::vector<std::array<double, 6>>& rig_block = run.rig_block;
  const std::vector<double>& fy_over_fx = run.fy_over_fx;
  const std::vector<std::array<double, 6>>& board = run.board;
  const std::vector<std::vector<bool>>& observed = run.observed;
  const std::vector<bool>& frame_used = run.frame_used;
  // 4. Final residuals.
  rep.view_rms.assign(num_cameras, std::vector<double>(num_frames, kNaN));
  rep.camera_rms.assign(num_cameras, 0.0);
  double total_sq = 0;
  size_t total_n = 0;
  for (size_t c = 0; c < num_cameras; ++c) {
    double cam_sq = 0;
    size_t cam_n = 0;
    for (size_t f = 0; f < num_frames; ++f) {
      if (!frame_used[f] || !observed[f][c]) continue;
      double view_sq = 0;
      for (size_t k = 0; k < n_corners; ++k) {
        CornerResidual r(object[k], corners[f][c][k], params.fix_aspect ? fy_over_fx[c] : 0.0);
        double res[2];
        r(intr[c].data(), dist[c].data(), rig_block[c].data(), board[f].data(), res);
        view_sq += res[0] * res[0] + res[1] * res[1];
      }
      rep.view_rms[c][f] = std::sqrt(view_sq / n_corners);
      cam_sq += view_sq;
      cam_n += n_corners;
    }
    rep.camera_rms[c] = cam_n ? std::sqrt(cam_sq / cam_n) : kNaN;
    total_sq += cam_sq;
    total_n += cam_n;
  }
  rep.rms = total_n ? std::sqrt(total_sq / total_n) : kNaN;
}

// The rig the blocks describe.
Rig rigOf(const RigCalibrationRun& run) {
  const size_t num_cameras = run.num_cameras;
  const BoardDetections& det = run.det;
  CalibrationReport& rep = run.rep;
  const std::vector<std::array<double, 4>>& intr = run.intr;
  const std::vector<std::array<double, 5>>& dist = run.dist;
  const std::vector<std::array<double, 6>>& rig_block = run.rig_block;
  Rig out;
  for (size_t c = 0; c < num_cameras; ++c) {
    Camera cam;
    cam.K << intr[c][0], 0, intr[c][2], 0, intr[c][1], intr[c][3], 0, 0, 1;
    cam.D = Eigen::VectorXd(5);
    for (int i = 0; i < 5; ++i) cam.D[i] = dist[c][i];
    cam.width = det.image_sizes[c].width;
    cam.height = det.image_sizes[c].height;
    out.cameras.push_back(cam);
    const Pose p = c == 0 ? Pose() : fromBlock(rig_block[c]);
    RigidTransform t;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) t.R(i, j) = p.R(i, j);
      t.t[i] = p.t[i];
    }
    out.poses.push_back(t);
    rep.baselines_mm[c] = t.t.norm();
  }
  out.rms = rep.rms;
  out.camera_rms = rep.camera_rms;
  return out;
}

}  // namespace

Rig calibrateRigFromDetections(const BoardDetections& det, const CalibrationParams& params,
                               const std::vector<std::string>& camera_labels,
                               CalibrationReport* report,
                               const std::vector<std::vector<std::string>>* frames) {
  CalibrationReport local;
  CalibrationReport& rep = report ? *report : local;
  if (det.image_sizes.empty() || det.corners.empty())
    throw Error("calibration: no cameras or no frames");
  if (params.square_mm <= 0 || !std::isfinite(params.square_mm))
    throw Error("calibration: the square size must be positive");
  RigCalibrationRun run(det, params, camera_labels, frames, rep);
  calibrateEachCamera(run);
  calibrateAgainstCameraOne(run);
  startJointRefinement(run);
  refineJointly(run);
  finalResiduals(run);
  return rigOf(run);
}

Rig calibrateRig(const std::vector<std::vector<std::string>>& frames,
                 const CalibrationParams& params, CalibrationReport* report) {
  CalibrationReport local;
  CalibrationReport& rep = report ? *report : local;
  BoardDetections det = detectBoards(frames, params, &rep);
  std::vector<std::string> labels(det.image_sizes.size());
  for (size_t c = 0; c < labels.size(); ++c) {
    for (const auto& f : frames) {
      if (c < f.size() && !f[c].empty()) {
        labels[c] = folderOf(f[c]);
        break;
      }
    }
    if (labels[c].empty()) labels[c] = "camera " + std::to_string(c + 1);
  }
  return calibrateRigFromDetections(det, params, labels, &rep, &frames);
}

}  // namespace aam25d
