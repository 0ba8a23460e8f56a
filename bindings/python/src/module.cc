// SPDX-License-Identifier: Apache-2.0
// The extension module apprentice._apprentice: every area in order (bindings.h).

#include "bindings.h"

PYBIND11_MODULE(_apprentice, m) {
  m.doc() = "apprentice's C++ engine; use the apprentice package, which re-exports it.";
  apprentice::python::BindCore(m);
  apprentice::python::BindHmm(m);
  // pyext's areas; Dataset first (the others take datasets).
  apprentice::python::BindDataset(m);
  apprentice::python::BindFeatures(m);
  apprentice::python::BindEngine(m);
  apprentice::python::BindRecognition(m);
  apprentice::python::BindRecognitionStreams(m);  // After BindRecognition: they take its _SvmHmm.
  apprentice::python::BindPbd(m);
}
