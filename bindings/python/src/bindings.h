// SPDX-License-Identifier: Apache-2.0
#pragma once
// What the pyext binding files share besides arrays.h: the Python-side holder
// of a Dataset (other bindings take datasets as arguments) and each file's
// Bind function, called by the module's init.

#include <pybind11/pybind11.h>

#include <memory>

#include "apprentice/core/dataset.h"

namespace apprentice::python {

namespace py = pybind11;

/// Datasets are shared between Python objects (a view of a dataset's frames
/// keeps it alive).
using DatasetPtr = std::shared_ptr<Dataset>;
/// The Dataset of a Python apprentice.Dataset. @throws TypeError otherwise.
const Dataset& DatasetOf(const py::handle& dataset);

void BindDataset(py::module_& m);      // dataset.cc: apprentice.Dataset
void BindFeatures(py::module_& m);     // features.cc: Pipeline, StreamingPipeline
void BindEngine(py::module_& m);       // engine.cc: Hmm, Hhmm
void BindRecognition(py::module_& m);  // recognition.cc: evaluations, SvmHmmRecognizer core
void BindPbd(py::module_& m);          // pbd.cc: seed 003's system

}  // namespace apprentice::python
