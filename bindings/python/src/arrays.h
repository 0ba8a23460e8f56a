// SPDX-License-Identifier: Apache-2.0
#pragma once
// Results handed back to numpy and Python objects, for the pyext areas
// (dataset, features, engine, recognition, pbd); the argument side (frames,
// lengths) is bindings.h's.

#include <cstdint>
#include <string>
#include <vector>

#include "bindings.h"

namespace apprentice::python {

/// A C-contiguous int32 array (symbols, label ids; other integer dtypes are converted).
using IntArray = py::array_t<int32_t, py::array::c_style | py::array::forcecast>;

/// The columns of a 2-D array (1 for a 1-D one). @throws InvalidArgument for other ranks.
Eigen::Index Columns(const py::array& x);

/// A T x D row-major matrix as a numpy array that takes ownership (no copy).
py::array ToNumpy(FrameMatrix m);
/// A column-major matrix / vector as a numpy array (one copy, to row-major).
py::array ToNumpy(const Eigen::MatrixXd& m);
py::array ToNumpy(const Eigen::VectorXd& v);
/// Doubles / integers as a 1-D array that takes ownership of the vector.
py::array ToNumpy(std::vector<double> v);
py::array ToNumpy(std::vector<int32_t> v);

/// Library JSON text (result files, Describe()s) as Python objects, through
/// the json module.
py::object JsonToPython(const std::string& text);
/// Python objects as JSON text (json.dumps).
std::string PythonToJson(const py::handle& value);

}  // namespace apprentice::python
