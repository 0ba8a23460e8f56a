// SPDX-License-Identifier: Apache-2.0
// The seed-001 recogniser live (issues 19 and 20): apprentice.recognition's
// SvmHmmStream (feature frames in: recognition::SvmHmmStream, the SVM and a
// fixed-lag Viterbi) and SvmHmmInputStream (raw frames of the recogniser's
// input channels in: recognition::SvmHmmInputStream, its feature pipeline and
// context stacking first) over the _SvmHmm core of recognition.cc. A push takes
// one frame or a (T, D) block; a block is checked whole before any frame goes
// in, so a refused block leaves the stream as it was. Each push returns the
// labels it decided as (first frame index, label ids), oldest first.

#include <cmath>
#include <cstdint>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/features/pipeline.h"
#include "apprentice/recognition/svm_hmm_input_stream.h"
#include "apprentice/recognition/svm_hmm_recognizer.h"
#include "arrays.h"

namespace apprentice::python {
namespace {

using recognition::SvmHmmRecognizer;

// numpy's spelling of a shape: (3,), (3, 5).
std::string ShapeOf(const py::array& a) {
  std::string out = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) {
    out += fmt::format("{}{}", k == 0 ? "" : ", ", a.shape(k));
  }
  return out + (a.ndim() == 1 ? ",)" : ")");
}

// The frames of one push: one frame of `width` values or a (T, width) array,
// every value finite (checked here for the whole block, before the stream sees
// a frame of it).
struct Block {
  FramesArray values;
  Eigen::Index rows = 0;
  Eigen::Index width = 0;
  std::span<const double> Row(Eigen::Index r) const {
    return {values.data() + r * width, static_cast<size_t>(width)};
  }
};

Block BlockOf(const py::handle& x, Eigen::Index width, const char* what) {
  Block b{py::cast<FramesArray>(x), 0, width};
  const py::array& a = b.values;
  if (a.ndim() == 1 && a.shape(0) == width) {
    b.rows = 1;
  } else if (a.ndim() == 2 && a.shape(1) == width) {
    b.rows = static_cast<Eigen::Index>(a.shape(0));
  } else {
    throw InvalidArgument(fmt::format(
        "{}: expected one frame of {} values or a (T, {}) array of frames, found shape {}", what,
        width, width, ShapeOf(a)));
  }
  for (Eigen::Index r = 0; r < b.rows; ++r) {
    const std::span<const double> row = b.Row(r);
    for (size_t c = 0; c < row.size(); ++c) {
      if (!std::isfinite(row[c])) {
        throw InvalidArgument(
            fmt::format("{}: frame {} of the block, value {} is {}, expected a finite number (the "
                        "block is refused whole)",
                        what, r, c, row[c]));
      }
    }
  }
  return b;
}

// The times of a block of input frames: `times` (one number per frame, or a
// scalar for one frame), else from the stream's rate and its frame count;
// finite and increasing from the previous frame's on (the block refused
// whole otherwise).
std::vector<double> TimesOf(const py::object& times, Eigen::Index rows, int64_t frames,
                            std::optional<double> rate_hz, std::optional<double> last_time) {
  std::vector<double> out;
  if (times.is_none()) {
    if (!rate_hz) {
      throw InvalidArgument(
          "svm-hmm input stream: times: expected the frames' times in seconds (the stream was "
          "made without rate_hz), found None");
    }
    for (Eigen::Index r = 0; r < rows; ++r) {
      out.push_back(static_cast<double>(frames + r) / *rate_hz);
    }
    return out;
  }
  const py::array_t<double, py::array::c_style | py::array::forcecast> t =
      py::cast<py::array_t<double, py::array::c_style | py::array::forcecast>>(times);
  if (!(t.ndim() == 1 && t.shape(0) == rows) && !(t.ndim() == 0 && rows == 1)) {
    throw InvalidArgument(fmt::format(
        "svm-hmm input stream: times: expected one time per frame ({} frames), found shape {}",
        rows, ShapeOf(t)));
  }
  out.assign(t.data(), t.data() + t.size());
  for (size_t k = 0; k < out.size(); ++k) {
    const std::optional<double> before = k > 0 ? std::optional<double>(out[k - 1]) : last_time;
    if (!std::isfinite(out[k]) || (before && !(out[k] > *before))) {
      throw InvalidArgument(fmt::format(
          "svm-hmm input stream: times[{}] is {}, expected a finite time after the previous "
          "frame's ({}; the block is refused whole)",
          k, out[k], before ? fmt::format("{}", *before) : "none"));
    }
  }
  return out;
}

// What a push or finish decided: (index of the first frame decided, label ids).
py::tuple Decided(int64_t first, std::vector<int32_t> ids) {
  return py::make_tuple(first, ToNumpy(std::move(ids)));
}

// Pushes every frame of a block without the GIL, one stream at a time (the
// mutex: two Python threads pushing to one stream wait for each other).
// `push(r)` pushes row r and appends the labels it decides. A frame the
// library refuses after the block's checks resets the stream (the labels of
// the block's earlier frames would be lost otherwise without a trace).
template <typename Stream, typename Push>
py::tuple PushBlock(Stream& s, Eigen::Index rows, Push push) {
  std::vector<int32_t> ids;
  int64_t first = 0;
  {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(s.mutex);
    first = s.decided;
    for (Eigen::Index r = 0; r < rows; ++r) {
      try {
        push(r, ids);
      } catch (const InvalidArgument& e) {
        s.Reset();
        throw InvalidArgument(
            fmt::format("frame {} of the block: {}; the stream was reset", r, e.what()));
      }
    }
    s.decided += static_cast<int64_t>(ids.size());
  }
  return Decided(first, std::move(ids));
}

template <typename Stream>
py::tuple FinishStream(Stream& s) {
  std::vector<int32_t> ids;
  int64_t first = 0;
  {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(s.mutex);
    first = s.decided;
    try {
      ids = s.stream.Finish();
    } catch (...) {
      s.Reset();
      throw;
    }
    s.Reset();
  }
  return Decided(first, std::move(ids));
}

template <typename Stream>
void ResetStream(Stream& s) {
  const std::lock_guard<std::mutex> lock(s.mutex);
  s.Reset();
}

// recognition::SvmHmmStream and the counts Python sees.
struct FeatureStream {
  FeatureStream(const SvmHmmRecognizer& r, int64_t lag)
      : dimension(r.dimension()), stream(r, lag) {}
  void Reset() {
    stream.Reset();
    decided = 0;
  }
  Eigen::Index dimension;
  recognition::SvmHmmStream stream;
  int64_t decided = 0;
  std::mutex mutex;
};

// recognition::SvmHmmInputStream, its input channels, rate and counts.
struct InputStream {
  InputStream(const SvmHmmRecognizer& r, int64_t lag, std::optional<double> rate)
      : stream(r, lag, rate), rate_hz(rate) {
    for (const Channel& c : r.features()->pipeline().input_channels()) channels.push_back(c.name);
  }
  void Reset() {
    stream.Reset();
    decided = frames = 0;
    last_time.reset();
  }
  recognition::SvmHmmInputStream stream;  // First: it refuses a recogniser without a pipeline.
  std::optional<double> rate_hz;
  std::vector<std::string> channels;
  int64_t decided = 0, frames = 0;
  std::optional<double> last_time;
  std::mutex mutex;
};

}  // namespace

void BindRecognitionStreams(py::module_& m) {
  py::class_<FeatureStream>(m, "_SvmHmmStream",
                            "The core of apprentice.recognition.SvmHmmStream: the library's "
                            "recognition::SvmHmmStream.")
      .def(py::init([](const SvmHmmRecognizer& r, int64_t lag) {
             return std::make_unique<FeatureStream>(r, lag);
           }),
           py::arg("recognizer"), py::arg("lag"), py::keep_alive<1, 2>())
      .def(
          "push",
          [](FeatureStream& s, const py::object& x) {
            const Block b = BlockOf(x, s.dimension, "svm-hmm stream");
            return PushBlock(s, b.rows, [&](Eigen::Index r, std::vector<int32_t>& ids) {
              if (const std::optional<int32_t> l = s.stream.Push(b.Row(r))) ids.push_back(*l);
            });
          },
          py::arg("X"),
          "One feature frame (D,) or a block (T, D): (first frame decided, label ids).")
      .def("finish", &FinishStream<FeatureStream>,
           "The labels of the frames not yet decided, as push; resets.")
      .def("reset", &ResetStream<FeatureStream>, "Drops the frames pushed since the last finish.")
      .def_property_readonly("lag", [](const FeatureStream& s) { return s.stream.lag(); })
      .def_property_readonly("frames", [](const FeatureStream& s) { return s.stream.frames(); })
      .def_property_readonly("decided", [](const FeatureStream& s) { return s.decided; });

  py::class_<InputStream>(m, "_SvmHmmInputStream",
                          "The core of apprentice.recognition.SvmHmmInputStream: the library's "
                          "recognition::SvmHmmInputStream.")
      .def(py::init([](const SvmHmmRecognizer& r, int64_t lag, std::optional<double> rate_hz) {
             return std::make_unique<InputStream>(r, lag, rate_hz);
           }),
           py::arg("recognizer"), py::arg("lag"), py::arg("rate_hz"), py::keep_alive<1, 2>())
      .def(
          "push",
          [](InputStream& s, const py::object& x, const py::object& times) {
            const Block b =
                BlockOf(x, static_cast<Eigen::Index>(s.channels.size()), "svm-hmm input stream");
            const std::vector<double> t = TimesOf(times, b.rows, s.frames, s.rate_hz, s.last_time);
            py::tuple out = PushBlock(s, b.rows, [&](Eigen::Index r, std::vector<int32_t>& ids) {
              const std::vector<int32_t> got = s.stream.Push(t[static_cast<size_t>(r)], b.Row(r));
              ids.insert(ids.end(), got.begin(), got.end());
              ++s.frames;
              s.last_time = t[static_cast<size_t>(r)];
            });
            return out;
          },
          py::arg("X"), py::arg("times"),
          "One input frame (D,) or a block (T, D) taken at `times` (None: from rate_hz): "
          "(first frame decided, label ids).")
      .def("finish", &FinishStream<InputStream>,
           "The labels of the frames not yet decided, as push; resets.")
      .def("reset", &ResetStream<InputStream>, "Drops the frames pushed since the last finish.")
      .def_property_readonly("latency", [](const InputStream& s) { return s.stream.latency(); })
      .def_property_readonly("channels", [](const InputStream& s) { return s.channels; })
      .def_property_readonly("rate_hz", [](const InputStream& s) { return s.rate_hz; })
      .def_property_readonly("frames", [](const InputStream& s) { return s.frames; })
      .def_property_readonly("decided", [](const InputStream& s) { return s.decided; });
}

}  // namespace apprentice::python
