#pragma once
// numpy arrays <-> the fitter's types, with the checks a Python caller needs: a wrong dtype,
// shape or memory layout is a TypeError or ValueError naming what was expected, never a crash.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace aam25d::python {

// An image: uint8 HxW (grey), HxWx3 (BGR, as cv2 reads it) or HxWx4 (BGRA), or float32 HxW;
// C-contiguous. The pixels are copied (a fit runs without the GIL).
cv::Mat imageFromArray(const pybind11::handle& object, const std::string& what = "image");

// An 8-bit BGR image (cv::imread's) as a new uint8 HxWx3 array.
pybind11::array_t<uint8_t> arrayFromBgrImage(const cv::Mat& image);

// A (rows, 2) float array of points (any float or integer dtype; converted to float64).
std::vector<Eigen::Vector2d> pointsFromArray(const pybind11::handle& object,
                                             const std::string& what);

// A rows x cols float64 array (copied).
Eigen::MatrixXd matrixFromArray(const pybind11::handle& object, int rows, int cols,
                                const std::string& what);

// A read-only numpy view of `data` (owned by `base`): shape and strides in elements.
pybind11::array_t<double> readOnlyView(const double* data, std::vector<pybind11::ssize_t> shape,
                                       std::vector<pybind11::ssize_t> strides,
                                       pybind11::handle base);

// Copies as new numpy arrays.
pybind11::array_t<double> toArray(const Eigen::MatrixXd& m);
pybind11::array_t<double> toArray(const Eigen::VectorXd& v);
pybind11::array_t<double> toArray(const std::vector<Eigen::Vector2d>& points);  // (n, 2)

}  // namespace aam25d::python
