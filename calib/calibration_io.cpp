#include "calib/calibration_io.h"

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <sstream>

#include "calib/calibration_text.h"
#include "common/atomic_file.h"
#include "common/error.h"

namespace aam25d {

namespace {

cv::Mat toMat(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < out.rows; ++r)
    for (int c = 0; c < out.cols; ++c) out.at<double>(r, c) = m(r, c);
  return out;
}

std::string key(const char* base, int i) { return base + std::to_string(i); }

class Reader {
 public:
  explicit Reader(const std::string& path) : path_(path) {
    if (!std::filesystem::exists(path)) throw Error(path, "file not found");
    if (std::filesystem::is_directory(path))
      throw Error(path, "is a folder, not a calibration file");
    // OpenCV parses the text that was read and checked (calibration_text.h), not the file again.
    const std::string text = readCalibrationText(path);
    try {
      if (!fs_.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY))
        throw Error(path, "cannot open as an OpenCV YAML/XML calibration file");
    } catch (const cv::Exception& e) {
      throw Error(path, "not a valid OpenCV YAML/XML file (" + std::string(e.err) + ")");
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      // OpenCV's parser lets std::length_error escape on an empty key (found by fuzzing).
      throw Error(path, "not a valid OpenCV YAML/XML file (" + std::string(e.what()) + ")");
    }
    if (fs_.root().empty() || !fs_.root().isMap())
      throw Error(path, "no calibration entries (empty or not a key/value file)");
  }

  bool has(const std::string& k) const { return !fs_[k].empty() && !fs_[k].isNone(); }

  cv::Mat matrix(const std::string& k) const {
    if (!has(k)) throw Error(path_, "missing key '" + k + "'");
    // OpenCV (4.6) allocates rows x cols before it reads the data: a mangled "rows:" made it ask
    // for 16 GiB (found by tests/fuzz/fuzz_calib_yaml). Check the header against the data first.
    const cv::FileNode node = fs_[k];
    if (node.isMap()) {
      const cv::FileNode rows = node["rows"], cols = node["cols"], data = node["data"];
      if (!rows.isInt() || !cols.isInt() || !data.isSeq() || static_cast<int>(rows) < 0 ||
          static_cast<int>(cols) < 0 ||
          static_cast<int64_t>(static_cast<int>(rows)) * static_cast<int>(cols) !=
              static_cast<int64_t>(data.size()))
        throw Error(path_, "key '" + k + "' is not a matrix (rows x cols disagree with its data)");
    }
    cv::Mat m;
    try {
      fs_[k] >> m;
    } catch (const cv::Exception& e) {
      throw Error(path_, "key '" + k + "' is not a matrix (" + std::string(e.err) + ")");
    }
    if (m.empty()) throw Error(path_, "key '" + k + "' is not a matrix (or is empty)");
    if (m.channels() != 1) throw Error(path_, "key '" + k + "' has multi-channel data");
    m.convertTo(m, CV_64F);
    if (!cv::checkRange(m, true, nullptr, -1e300, 1e300))
      throw Error(path_, "key '" + k + "' holds non-finite values");
    return m;
  }

  cv::Mat matrix(const std::string& k, int rows, int cols) const {
    cv::Mat m = matrix(k);
    if (m.rows != rows || m.cols != cols) {
      std::ostringstream msg;
      msg << "key '" << k << "' is " << m.rows << "x" << m.cols << ", expected " << rows << "x"
          << cols;
      throw Error(path_, msg.str());
    }
    return m;
  }

  cv::Mat vector3(const std::string& k) const {
    cv::Mat m = matrix(k);
    if (m.total() != 3 || (m.rows != 1 && m.cols != 1))
      throw Error(path_, "key '" + k + "' must be a 3-vector (3x1 or 1x3)");
    return m.reshape(1, 3);
  }

  double number(const std::string& k) const {
    const cv::FileNode n = fs_[k];
    if (!n.isReal() && !n.isInt()) throw Error(path_, "key '" + k + "' is not a number");
    double v = static_cast<double>(n);
    if (!std::isfinite(v)) throw Error(path_, "key '" + k + "' is not finite");
    return v;
  }

  cv::Size size(const std::string& k) const {
    const cv::FileNode n = fs_[k];
    if (!n.isSeq() || n.size() != 2 || !(n[0].isInt() || n[0].isReal()))
      throw Error(path_, "key '" + k + "' must be [width, height]");
    cv::Size s(static_cast<int>(n[0]), static_cast<int>(n[1]));
    if (s.width <= 0 || s.height <= 0) throw Error(path_, "key '" + k + "' is not a valid size");
    return s;
  }

  Eigen::Matrix3d intrinsics(const std::string& k) const {
    cv::Mat m = matrix(k, 3, 3);
    Eigen::Matrix3d K;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K(r, c) = m.at<double>(r, c);
    if (K(0, 0) <= 0 || K(1, 1) <= 0)
      throw Error(path_, "key '" + k + "': focal lengths fx, fy must be positive");
    if (std::abs(K(1, 0)) > 1e-12 || std::abs(K(2, 0)) > 1e-12 || std::abs(K(2, 1)) > 1e-12 ||
        std::abs(K(2, 2) - 1.0) > 1e-9)
      throw Error(path_, "key '" + k + "' is not a camera matrix (last row must be 0 0 1)");
    if (std::abs(K.determinant()) < 1e-9)
      throw Error(path_, "key '" + k + "' is singular (determinant ~ 0)");
    return K;
  }

  Eigen::VectorXd distortion(const std::string& k) const {
    cv::Mat m = matrix(k);
    const size_t n = m.total();
    if ((m.rows != 1 && m.cols != 1) || (n != 4 && n != 5 && n != 8))
      throw Error(path_, "key '" + k + "' must hold 4, 5 or 8 distortion coefficients");
    m = m.reshape(1, static_cast<int>(n));
    Eigen::VectorXd D(static_cast<Eigen::Index>(n));
    for (size_t i = 0; i < n; ++i)
      D[static_cast<Eigen::Index>(i)] = m.at<double>(static_cast<int>(i));
    return D;
  }

  Eigen::Matrix3d rotation(const std::string& k) const {
    cv::Mat m = matrix(k, 3, 3);
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = m.at<double>(r, c);
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-5 ||
        R.determinant() < 0)
      throw Error(path_, "key '" + k + "' is not a rotation matrix");
    return R;
  }

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  cv::FileStorage fs_;
};

void readImageSize(const Reader& in, int i, Camera* cam, bool required) {
  cv::Size s;
  if (in.has(key("image_size", i))) {
    s = in.size(key("image_size", i));
  } else if (in.has("image_size")) {
    s = in.size("image_size");
  } else if (required) {
    throw Error(in.path(), "missing key '" + key("image_size", i) + "' (or 'image_size')");
  }
  cam->width = s.width;
  cam->height = s.height;
}

}  // namespace

void writeRig(const std::string& path, const Rig& rig) {
  if (rig.cameras.empty()) throw Error(path, "refusing to write a rig without cameras");
  if (rig.poses.size() != rig.cameras.size())
    throw Error(path, "rig has " + std::to_string(rig.cameras.size()) + " cameras but " +
                          std::to_string(rig.poses.size()) + " poses");
  // Composed in memory and written through writeFileAtomically: cv::FileStorage does not report
  // a failed write (a full disk), so writing it to the file directly could rename a truncated
  // file into place.
  std::string text;
  {
    cv::FileStorage fs;
    try {
      fs.open(".yml",
              cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    } catch (const cv::Exception& e) {
      throw Error(path, "cannot compose the calibration file (" + std::string(e.err) + ")");
    }
    if (!fs.isOpened()) throw Error(path, "cannot compose the calibration file");
    const int n = static_cast<int>(rig.cameras.size());
    fs << "num_cameras" << n;
    fs << "image_size" << cv::Size(rig.cameras[0].width, rig.cameras[0].height);
    fs << "rms" << rig.rms;
    fs << "camera_rms" << rig.camera_rms;
    for (int i = 1; i <= n; ++i) {
      const Camera& cam = rig.cameras[i - 1];
      const RigidTransform& pose = rig.poses[i - 1];
      fs << key("K", i) << toMat(cam.K);
      // A camera without distortion still gets the 5 coefficients OpenCV expects.
      const Eigen::VectorXd D = cam.D.size() ? cam.D : Eigen::VectorXd::Zero(5);
      fs << key("D", i) << toMat(D.transpose());
      fs << key("R", i) << toMat(pose.R);
      fs << key("T", i) << toMat(pose.t);
      fs << key("image_size", i) << cv::Size(cam.width, cam.height);
      if (static_cast<size_t>(i - 1) < rig.camera_rms.size())
        fs << key("rms", i) << rig.camera_rms[i - 1];
    }
    text = fs.releaseAndGetString();
  }
  // A .gz name gets gzip data, as OpenCV writes it, so that both can read the file back.
  if (isGzipPath(path)) text = gzipText(text);
  writeFileAtomically(path, [&](std::ostream& out) { out << text; });
}

Rig readRig(const std::string& path) {
  Reader in(path);
  int n = 0;
  if (in.has("num_cameras")) {
    const double v = in.number("num_cameras");
    if (v < 1 || v > 64 || v != std::floor(v))
      throw Error(path, "key 'num_cameras' must be a whole number between 1 and 64");
    n = static_cast<int>(v);
  } else {
    while (in.has(key("K", n + 1))) ++n;  // hand-written files may leave the count out
    if (n == 0) throw Error(path, "missing key 'num_cameras' (and no 'K1')");
  }
  Rig rig;
  for (int i = 1; i <= n; ++i) {
    Camera cam;
    cam.K = in.intrinsics(key("K", i));
    cam.D = in.distortion(key("D", i));
    readImageSize(in, i, &cam, true);
    RigidTransform pose;
    if (i > 1 || in.has("R1") || in.has("T1")) {
      pose.R = in.rotation(key("R", i));
      cv::Mat T = in.vector3(key("T", i));
      pose.t = Eigen::Vector3d(T.at<double>(0), T.at<double>(1), T.at<double>(2));
    }
    rig.cameras.push_back(cam);
    rig.poses.push_back(pose);
  }
  if (in.has("rms")) rig.rms = in.number("rms");
  for (int i = 1; i <= n; ++i)
    rig.camera_rms.push_back(in.has(key("rms", i)) ? in.number(key("rms", i)) : 0.0);
  return rig;
}

Camera readCameraIntrinsics(const std::string& path, int index) {
  Reader in(path);
  if (index < 1) throw Error(path, "camera index must be 1 or more");
  Camera cam;
  const std::string k = key("K", index), m = key("M", index);
  if (in.has(k)) {
    cam.K = in.intrinsics(k);
  } else if (in.has(m)) {
    cam.K = in.intrinsics(m);
  } else {
    throw Error(path, "missing key '" + k + "' (or '" + m + "')");
  }
  cam.D = in.distortion(key("D", index));
  readImageSize(in, index, &cam, false);
  return cam;
}

}  // namespace aam25d
