#include "numpy_convert.h"

#include <cstring>

namespace py = pybind11;

namespace aam25d::python {

namespace {

py::array asArray(const py::handle& object, const std::string& what) {
  if (!py::isinstance<py::array>(object))
    throw py::type_error(what + " must be a numpy array, got " +
                         std::string(py::str(py::type::of(object).attr("__name__"))));
  return py::reinterpret_borrow<py::array>(object);
}

std::string shapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

}  // namespace

cv::Mat imageFromArray(const py::handle& object, const std::string& what) {
  const py::array a = asArray(object, what);
  const bool u8 = a.dtype().is(py::dtype::of<uint8_t>());
  const bool f32 = a.dtype().is(py::dtype::of<float>());
  if (!u8 && !f32)
    throw py::type_error(what + " must be uint8 (grey, BGR or BGRA) or float32 (grey), got " +
                         std::string(py::str(a.dtype())));
  const int channels = a.ndim() == 2 ? 1 : (a.ndim() == 3 ? static_cast<int>(a.shape(2)) : 0);
  if (channels != 1 && channels != 3 && channels != 4)
    throw py::value_error(what + " must be HxW, HxWx3 or HxWx4, got shape " + shapeText(a));
  if (f32 && channels != 1)
    throw py::value_error(what + ": a float32 image must be grey (HxW), got shape " + shapeText(a));
  if (!(a.flags() & py::array::c_style))
    throw py::value_error(what + " must be C-contiguous (numpy.ascontiguousarray)");
  const int rows = static_cast<int>(a.shape(0)), cols = static_cast<int>(a.shape(1));
  if (rows < 1 || cols < 1) throw py::value_error(what + " is empty, shape " + shapeText(a));
  const int type = u8 ? CV_MAKETYPE(CV_8U, channels) : CV_32FC1;
  cv::Mat image(rows, cols, type);
  std::memcpy(image.data, a.data(), image.total() * image.elemSize());
  return image;
}

py::array_t<uint8_t> arrayFromBgrImage(const cv::Mat& image) {
  CV_Assert(image.type() == CV_8UC3);
  py::array_t<uint8_t> out({static_cast<py::ssize_t>(image.rows),
                            static_cast<py::ssize_t>(image.cols), static_cast<py::ssize_t>(3)});
  for (int r = 0; r < image.rows; ++r)
    std::memcpy(out.mutable_data(r, 0, 0), image.ptr(r), static_cast<size_t>(image.cols) * 3);
  return out;
}

std::vector<Eigen::Vector2d> pointsFromArray(const py::handle& object, const std::string& what) {
  const py::array a = asArray(object, what);
  if (a.ndim() != 2 || a.shape(1) != 2)
    throw py::value_error(what + " must have shape (points, 2), got " + shapeText(a));
  if (a.dtype().kind() != 'f' && a.dtype().kind() != 'i' && a.dtype().kind() != 'u')
    throw py::type_error(what + " must hold numbers, got " + std::string(py::str(a.dtype())));
  const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  std::vector<Eigen::Vector2d> points;
  for (py::ssize_t i = 0; i < d.shape(0); ++i) points.emplace_back(d.at(i, 0), d.at(i, 1));
  return points;
}

Eigen::MatrixXd matrixFromArray(const py::handle& object, int rows, int cols,
                                const std::string& what) {
  const py::array a = asArray(object, what);
  const bool vector_ok = cols == 1 && a.ndim() == 1 && a.shape(0) == rows;
  if (!vector_ok && !(a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols))
    throw py::value_error(what + " must have shape (" + std::to_string(rows) +
                          (cols == 1 ? ",)" : ", " + std::to_string(cols) + ")") + ", got " +
                          shapeText(a));
  if (a.dtype().kind() != 'f' && a.dtype().kind() != 'i' && a.dtype().kind() != 'u')
    throw py::type_error(what + " must hold numbers, got " + std::string(py::str(a.dtype())));
  const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  Eigen::MatrixXd m(rows, cols);
  const double* p = d.data();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = p[r * cols + c];
  return m;
}

py::array_t<double> readOnlyView(const double* data, std::vector<py::ssize_t> shape,
                                 std::vector<py::ssize_t> strides, py::handle base) {
  for (py::ssize_t& s : strides) s *= static_cast<py::ssize_t>(sizeof(double));
  py::array_t<double> view(shape, strides, data, base);
  py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return view;
}

py::array_t<double> toArray(const Eigen::MatrixXd& m) {
  py::array_t<double> a({m.rows(), m.cols()});
  auto w = a.mutable_unchecked<2>();
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) w(r, c) = m(r, c);
  return a;
}

py::array_t<double> toArray(const Eigen::VectorXd& v) {
  py::array_t<double> a(v.size());
  std::memcpy(a.mutable_data(), v.data(), sizeof(double) * v.size());
  return a;
}

py::array_t<double> toArray(const std::vector<Eigen::Vector2d>& points) {
  py::array_t<double> a({static_cast<py::ssize_t>(points.size()), py::ssize_t{2}});
  auto w = a.mutable_unchecked<2>();
  for (size_t i = 0; i < points.size(); ++i) {
    w(i, 0) = points[i].x();
    w(i, 1) = points[i].y();
  }
  return a;
}

}  // namespace aam25d::python
