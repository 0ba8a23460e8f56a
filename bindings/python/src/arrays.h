// SPDX-License-Identifier: Apache-2.0
#pragma once
// numpy <-> library conversions shared by the pyext binding files (dataset,
// features, engine, recognition, pbd): sequences concatenated along the first
// axis with their lengths (hmmlearn's convention), read without copies when
// the array is C-contiguous of the right dtype, and matrices handed back to
// numpy without a copy (the array owns the moved Eigen matrix).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/time_series.h"
#include "apprentice/models/emissions_discrete.h"

namespace apprentice::python {

namespace py = pybind11;

/// A C-contiguous float64 array (a copy only when the input is not one).
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
/// A C-contiguous int32 array (symbols; other integer dtypes are converted).
using IntArray = py::array_t<int32_t, py::array::c_style | py::array::forcecast>;

/// The sequence lengths: `lengths` (each >= 1, summing to `total`), or one
/// sequence of all `total` rows when None.
/// @throws InvalidArgument naming the mismatch.
std::vector<Eigen::Index> SplitLengths(const std::optional<std::vector<int64_t>>& lengths,
                                       Eigen::Index total);

/// Rows of a 1-D (one column) or 2-D float64 array as T x D frames, split by
/// `lengths`: views into `x`'s buffer (which the caller keeps alive).
std::vector<ConstFramesView> FrameViews(const DoubleArray& x,
                                        const std::optional<std::vector<int64_t>>& lengths);

/// The columns of a 2-D array (1 for a 1-D one). @throws InvalidArgument for other ranks.
Eigen::Index Columns(const py::array& x);

/// A T x D row-major matrix as a numpy array that takes ownership (no copy).
py::array ToNumpy(FrameMatrix m);
/// Any column-major matrix / vector as a numpy array (copied to row-major).
py::array ToNumpy(const Eigen::MatrixXd& m);
py::array ToNumpy(const Eigen::VectorXd& v);
/// Integers as a 1-D int32 / int64 array.
py::array ToNumpy(std::vector<int32_t> v);

/// A library JSON value as Python objects (dict / list / float ...), through
/// the json module (result files, Describe()s).
py::object JsonToPython(const std::string& text);
/// Python objects as JSON text (json.dumps).
std::string PythonToJson(const py::handle& value);

}  // namespace apprentice::python
