#pragma once
// Eigen matrices and vectors as JSON: a matrix is a list of rows, a vector a flat list.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

namespace aam25d {

inline nlohmann::json matrixToJson(const Eigen::MatrixXd& M) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < M.cols(); ++c) row.push_back(M(r, c));
    rows.push_back(row);
  }
  return rows;
}

inline nlohmann::json vectorToJson(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

// Throws std::runtime_error (or nlohmann::json::exception) on a ragged or non-numeric matrix;
// callers turn it into an aam25d::Error naming their file.
inline Eigen::MatrixXd matrixFromJson(const nlohmann::json& j) {
  const Eigen::Index rows = static_cast<Eigen::Index>(j.size());
  const Eigen::Index cols = rows ? static_cast<Eigen::Index>(j.at(0).size()) : 0;
  Eigen::MatrixXd M(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    if (static_cast<Eigen::Index>(j.at(r).size()) != cols)
      throw std::runtime_error("ragged matrix");
    for (Eigen::Index c = 0; c < cols; ++c) M(r, c) = j.at(r).at(c).get<double>();
  }
  return M;
}

inline Eigen::VectorXd vectorFromJson(const nlohmann::json& j) {
  const std::vector<double> v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace aam25d
