// SPDX-License-Identifier: Apache-2.0
#pragma once

// The extension module apprentice._apprentice, one .cc per area. Each area
// defines one Bind function below, called in order from module.cc (to add an
// area: a new .cc with its Bind function, its declaration here, its call in
// module.cc, the .cc in CMakeLists.txt). Shared conversions between numpy and
// the engine live here too (defined in core.cc), so no area converts on its own.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <Eigen/Core>

#include "apprentice/core/dataset.h"
#include "apprentice/core/time_series.h"

namespace apprentice::python {

namespace py = pybind11;

/// The exception classes (apprentice.Error, InputError, UsageError, IoError)
/// and the translator from the apprentice::Error family; numpy helpers;
/// __version__.
void BindCore(py::module_& m);
/// apprentice._apprentice.hmm: the engine calls under apprentice.hmm's estimators.
void BindHmm(py::module_& m);
/// The rest of the library (helper "pyext"), each in apprentice._apprentice.<area>:
void BindDataset(py::module_& m);      // dataset.cc: Dataset (apprentice.dataset)
void BindFeatures(py::module_& m);     // features.cc: Pipeline, StreamingPipeline
void BindEngine(py::module_& m);       // engine.cc: the engine's Hmm, Hhmm (apprentice.models)
void BindRecognition(py::module_& m);  // recognition.cc: evaluations, the seed-001 recogniser
void BindRecognitionStreams(py::module_& m);  // recognition_streams.cc: its live streams
void BindPbd(py::module_& m);                 // pbd.cc: seed 003's system (apprentice.pbd)

/// Frames as numpy gives them, for functions that take them as arguments: a
/// C-contiguous float64 (T, D) array maps without a copy; pybind11 converts any
/// other layout or dtype (one copy) before the call.
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using FramesRef = Eigen::Ref<const RowMatrix>;

/// A C-contiguous float64 array (pybind11 converts on cast when needed).
using FramesArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// X as a C-contiguous float64 (n_samples, n_features) array: X itself when it
/// is one (no copy), else one converted copy.
/// @throws InvalidArgument unless X has two axes.
FramesArray AsFrames(const py::handle& x);

/// hmmlearn's `lengths`: None = one sequence of every row.
using Lengths = std::optional<std::vector<int64_t>>;

/// The sequence lengths of `lengths` over `total` rows.
/// @throws InvalidArgument unless every length is >= 1 and they sum to `total`.
std::vector<int64_t> CheckLengths(const Lengths& lengths, int64_t total);

/// Views of consecutive rows of `x` (no copy), one per length; valid while
/// `x` lives.
struct FrameSequences {
  std::vector<ConstFramesView> views;
  std::vector<int64_t> offsets;  ///< First row of each sequence.
};
/// @throws InvalidArgument as CheckLengths.
FrameSequences SplitFrames(const FramesArray& x, const Lengths& lengths);

/// Datasets are shared between Python objects (a view of a dataset's frames
/// keeps its dataset alive); other areas take them as arguments.
using DatasetPtr = std::shared_ptr<Dataset>;
/// The Dataset of a Python apprentice.Dataset. @throws TypeError otherwise.
const Dataset& DatasetOf(const py::handle& dataset);

}  // namespace apprentice::python
