// SPDX-License-Identifier: Apache-2.0
#include "arrays.h"

#include <fmt/format.h>

#include <utility>

#include "apprentice/core/error.h"

namespace apprentice::python {

Eigen::Index Columns(const py::array& x) {
  if (x.ndim() == 1) return 1;
  if (x.ndim() == 2) return static_cast<Eigen::Index>(x.shape(1));
  throw InvalidArgument(
      fmt::format("X has {} dimensions, expected a 2-D array (frames x channels)", x.ndim()));
}

py::array ToNumpy(FrameMatrix m) {
  auto* owned = new FrameMatrix(std::move(m));
  py::capsule free(owned, [](void* p) { delete static_cast<FrameMatrix*>(p); });
  return py::array_t<double>({owned->rows(), owned->cols()}, owned->data(), free);
}

py::array ToNumpy(const Eigen::MatrixXd& m) { return ToNumpy(FrameMatrix(m)); }

py::array ToNumpy(const Eigen::VectorXd& v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

py::array ToNumpy(std::vector<double> v) {
  auto* owned = new std::vector<double>(std::move(v));
  py::capsule free(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>(static_cast<py::ssize_t>(owned->size()), owned->data(), free);
}

py::array ToNumpy(std::vector<int32_t> v) {
  auto* owned = new std::vector<int32_t>(std::move(v));
  py::capsule free(owned, [](void* p) { delete static_cast<std::vector<int32_t>*>(p); });
  return py::array_t<int32_t>(static_cast<py::ssize_t>(owned->size()), owned->data(), free);
}

py::object JsonToPython(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

std::string PythonToJson(const py::handle& value) {
  return py::module_::import("json").attr("dumps")(value).cast<std::string>();
}

}  // namespace apprentice::python
