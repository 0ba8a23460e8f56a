// SPDX-License-Identifier: Apache-2.0
// Exceptions, numpy conversions and the version of the Python module.

#include <Python.h>

#include <string>

#include "apprentice/core/error.h"
#include "apprentice/version.h"
#include "bindings.h"

namespace apprentice::python {
namespace {

// The Python classes of the apprentice::Error family, created once in BindCore
// and kept alive by the module (which holds a reference as an attribute).
PyObject* g_error = nullptr;
PyObject* g_input_error = nullptr;
PyObject* g_usage_error = nullptr;
PyObject* g_io_error = nullptr;

// A new exception class `apprentice.NAME` deriving from `bases` (a tuple).
PyObject* NewException(py::module_& m, const char* name, const char* doc, py::tuple bases) {
  const std::string qualified = std::string("apprentice.") + name;
  PyObject* cls = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
  if (cls == nullptr) throw py::error_already_set();
  m.attr(name) = py::handle(cls);  // The module's reference; `cls` keeps ours.
  return cls;
}

// Raises `cls(message)` with the first diagnostic's position as attributes
// (file, line, column, json_pointer; None when unknown), so that a caller can
// point at the input without parsing the message.
void RaiseInputError(const InputError& e) {
  py::gil_scoped_acquire gil;
  py::object instance = py::reinterpret_borrow<py::object>(g_input_error)(e.what());
  py::object none = py::none();
  const Location* where = e.diagnostics().empty() ? nullptr : &e.diagnostics().front().where;
  instance.attr("file") = where && !where->file.empty() ? py::str(where->file) : none;
  instance.attr("line") = where && where->line > 0 ? py::int_(where->line) : none;
  instance.attr("column") = where && where->column > 0 ? py::int_(where->column) : none;
  instance.attr("json_pointer") =
      where && !where->json_pointer.empty() ? py::str(where->json_pointer) : none;
  PyErr_SetObject(g_input_error, instance.ptr());
}

}  // namespace

std::vector<int64_t> CheckLengths(const Lengths& lengths, int64_t total) {
  if (!lengths) {
    if (total < 1) throw InvalidArgument("X: expected at least one sample, found 0");
    return {total};
  }
  int64_t sum = 0;
  for (size_t k = 0; k < lengths->size(); ++k) {
    const int64_t len = (*lengths)[k];
    if (len < 1) {
      throw InvalidArgument("lengths[" + std::to_string(k) + "]: expected a length >= 1, found " +
                            std::to_string(len));
    }
    sum += len;
  }
  if (lengths->empty() || sum != total) {
    throw InvalidArgument("lengths: expected lengths summing to the " + std::to_string(total) +
                          " samples of X, found " + std::to_string(lengths->size()) +
                          " lengths summing to " + std::to_string(sum));
  }
  return *lengths;
}

FramesArray AsFrames(const py::handle& x) {
  FramesArray a = py::cast<FramesArray>(x);
  if (a.ndim() != 2) {
    throw InvalidArgument("X: expected a 2-D array (n_samples, n_features), found " +
                          std::to_string(a.ndim()) + " axes");
  }
  return a;
}

FrameSequences SplitFrames(const FramesArray& x, const Lengths& lengths) {
  FrameSequences out;
  const int64_t rows = x.shape(0), cols = x.shape(1);
  int64_t offset = 0;
  for (int64_t len : CheckLengths(lengths, rows)) {
    out.offsets.push_back(offset);
    out.views.emplace_back(x.data() + offset * cols, len, cols);
    offset += len;
  }
  return out;
}

void BindCore(py::module_& m) {
  g_error = NewException(m, "Error",
                         "Base of every exception apprentice raises on purpose "
                         "(C++ apprentice::Error).",
                         py::make_tuple(py::handle(PyExc_RuntimeError)));
  g_input_error = NewException(
      m, "InputError",
      "The input data is invalid (C++ apprentice::InputError; the CLI's exit code 3). The "
      "message starts with file:line:column or file:/json/pointer when known; the attributes "
      "file, line, column and json_pointer hold the first diagnostic's position (None when "
      "unknown).",
      py::make_tuple(py::handle(g_error), py::handle(PyExc_ValueError)));
  g_usage_error = NewException(
      m, "UsageError",
      "An invalid argument or option value (C++ apprentice::InvalidArgument; the CLI's exit "
      "code 2).",
      py::make_tuple(py::handle(g_error), py::handle(PyExc_ValueError)));
  g_io_error = NewException(
      m, "IoError", "Writing a file failed (C++ apprentice::IoError; the CLI's exit code 1).",
      py::make_tuple(py::handle(g_error), py::handle(PyExc_OSError)));

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      RaiseInputError(e);
    } catch (const InvalidArgument& e) {
      PyErr_SetString(g_usage_error, e.what());
    } catch (const IoError& e) {
      PyErr_SetString(g_io_error, e.what());
    } catch (const Error& e) {
      PyErr_SetString(g_error, e.what());
    }
  });

  m.attr("__version__") = APPRENTICE_VERSION;
  m.attr("git_commit") = APPRENTICE_GIT_COMMIT;

  m.def(
      "_frames_address",
      [](const py::object& x) { return reinterpret_cast<std::uintptr_t>(AsFrames(x).data()); },
      py::arg("X"),
      "The address of the first value of X as the engine sees it through AsFrames (the "
      "estimators' path): X's own data for a C-contiguous float64 array (no copy), a "
      "converted copy otherwise. For tests.");
  m.def(
      "_ref_address", [](const FramesRef& x) { return reinterpret_cast<std::uintptr_t>(x.data()); },
      py::arg("X"), "The same through an Eigen::Ref<const RowMatrix> argument. For tests.");
  m.def(
      "_raise",
      [](const std::string& kind, const std::string& file, int64_t line, int64_t column) {
        if (kind == "input")
          ThrowInputError(Location{.file = file, .line = line, .column = column},
                          "expected a test, found one");
        if (kind == "usage") throw InvalidArgument("expected a test, found one");
        if (kind == "io") throw IoError("cannot write " + file);
        throw Error("unexpected test failure");
      },
      py::arg("kind"), py::arg("file") = "", py::arg("line") = 0, py::arg("column") = 0,
      "Throws a C++ apprentice::Error of `kind` (input, usage, io or other), for tests of the "
      "exception mapping.");
}

}  // namespace apprentice::python
