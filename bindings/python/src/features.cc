// SPDX-License-Identifier: Apache-2.0
// apprentice.Pipeline and apprentice.StreamingPipeline: feature pipelines
// (features/pipeline.h) from a specification, fitted on numpy sequences or a
// dataset's stream as `features fit` fits them (CheckLengths first, one
// sequence at a time), run batch or one frame at a time, saved as the same
// "pipeline" model file.

#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/provenance.h"
#include "apprentice/features/pipeline.h"
#include "apprentice/io/json.h"
#include "apprentice/io/sequence_input.h"
#include "arrays.h"

namespace apprentice::python {
namespace {

using features::Pipeline;
using features::StreamingPipeline;

std::vector<Channel> ChannelsOf(const std::vector<std::string>& names) {
  std::vector<Channel> out;
  for (const auto& n : names) out.push_back({n, ""});
  return out;
}

std::vector<std::string> NamesOf(const std::vector<Channel>& channels) {
  std::vector<std::string> out;
  for (const auto& c : channels) out.push_back(c.name);
  return out;
}

// The sequences of X as series with `channels` at `rate_hz`.
std::vector<TimeSeries> SeriesOf(const py::object& data, const Lengths& lengths,
                                 const std::vector<Channel>& channels, double rate_hz) {
  const FramesArray x = AsFrames(data);
  std::vector<TimeSeries> out;
  for (const auto& v : SplitFrames(x, lengths).views) {
    out.push_back(TimeSeries::WithRate(FrameMatrix(v), channels, rate_hz));
  }
  return out;
}

void FitSeries(Pipeline& p, const std::vector<TimeSeries>& series) {
  std::vector<features::SeriesLength> lengths;
  for (const auto& s : series) lengths.push_back(features::LengthOf(s));
  p.CheckLengths(lengths, "fitted on");
  py::gil_scoped_release release;
  p.Fit(series);
}

void FitDataset(Pipeline& p, const Dataset& d, const std::string& stream) {
  const StreamDefinition& def = io::FindStream(d, stream);
  std::vector<features::SeriesLength> lengths;
  for (const auto& demo : d.demonstrations())
    lengths.push_back(features::LengthOf(demo.stream(def.name)));
  p.CheckLengths(lengths, "fitted on");
  py::gil_scoped_release release;
  p.Fit(def.channels, d.size(), [&](size_t i) { return d[i].stream(def.name); });
}

// The pipeline, once fitted (its channels are defined only then).
const Pipeline& Fitted(const Pipeline& p) {
  if (!p.fitted()) throw InvalidArgument("the pipeline is not fitted: call fit first");
  return p;
}

}  // namespace

void BindFeatures(py::module_& m) {
  py::class_<Pipeline>(m, "Pipeline", R"(A feature pipeline (features/pipeline.h): steps
written as JSON (docs/features.md), fitted once on training sequences, then run
unchanged in batch (transform) or streaming (StreamingPipeline).)")
      .def(py::init([](const py::object& spec) {
             const std::string text =
                 py::isinstance<py::str>(spec) ? spec.cast<std::string>() : PythonToJson(spec);
             const io::JsonDocument doc = io::ParseJson(text, "<pipeline spec>");
             return Pipeline::FromSpec(doc.root());
           }),
           py::arg("spec"),
           "From a specification: a list of steps (Python objects or JSON text), e.g. "
           "[{\"median\": {\"window\": 7}}, {\"scale\": {\"type\": \"min-max\"}}].")
      .def_static(
          "load", [](const std::string& path) { return features::ReadPipelineFile(path).pipeline; },
          py::arg("path"), "Reads a fitted pipeline model file.")
      .def_static("load_spec", &features::ReadPipelineSpec, py::arg("path"),
                  "Reads a specification file (a JSON list of steps).")
      .def(
          "fit",
          [](Pipeline& p, const py::object& data, Lengths lengths,
             std::optional<std::vector<std::string>> channels, double rate_hz,
             const std::string& stream) -> Pipeline& {
            if (py::hasattr(data, "frames") && py::hasattr(data, "folds")) {
              FitDataset(p, DatasetOf(data), stream);
              return p;
            }
            const FramesArray x = AsFrames(data);
            std::vector<std::string> names;
            if (channels) {
              names = *channels;
            } else {
              for (Eigen::Index c = 0; c < Columns(x); ++c) names.push_back(fmt::format("x{}", c));
            }
            FitSeries(p, SeriesOf(x, lengths, ChannelsOf(names), rate_hz));
            return p;
          },
          py::arg("data"), py::arg("lengths") = py::none(), py::kw_only(),
          py::arg("channels") = py::none(), py::arg("rate_hz") = 100.0, py::arg("stream") = "",
          py::return_value_policy::reference_internal,
          R"(Fits the learning steps: on a Dataset's `stream` (default the primary one),
as `features fit`, or on X split by `lengths`, with `channels` (default x0,
x1, ...) at `rate_hz`. Returns self.)")
      .def(
          "transform",
          [](const Pipeline& p, const py::object& x, Lengths lengths,
             std::optional<double> rate_hz) -> py::object {
            const std::vector<TimeSeries> in =
                SeriesOf(x, lengths, Fitted(p).input_channels(), rate_hz.value_or(100.0));
            std::vector<TimeSeries> out;
            {
              py::gil_scoped_release release;
              for (const auto& s : in) out.push_back(p.Apply(s));
            }
            Eigen::Index rows = 0;
            std::vector<int64_t> out_lengths;
            for (const auto& s : out) rows += s.num_frames(), out_lengths.push_back(s.num_frames());
            FrameMatrix y(rows, static_cast<Eigen::Index>(p.output_channels().size()));
            Eigen::Index at = 0;
            for (const auto& s : out) {
              y.middleRows(at, s.num_frames()) = s.frames();
              at += s.num_frames();
            }
            if (!lengths) return ToNumpy(std::move(y));
            return py::make_tuple(ToNumpy(std::move(y)), out_lengths);
          },
          py::arg("X"), py::arg("lengths") = py::none(), py::kw_only(),
          py::arg("rate_hz") = py::none(),
          R"(Runs every step on each sequence of X (the input channels' columns) sampled at
`rate_hz` (default 100). Returns Y, or (Y, lengths) when `lengths` is given (a
resampling step changes them).)")
      .def(
          "save",
          [](const Pipeline& p, const std::string& path, const std::string& command_line) {
            // `features fit` records no seed and one thread.
            features::WritePipelineFile(path, p, CurrentProvenance(command_line, std::nullopt, 1));
          },
          py::arg("path"), py::kw_only(), py::arg("command_line") = "",
          "Writes the fitted pipeline as a \"pipeline\" model file, atomically.")
      .def("to_json", [](const Pipeline& p) { return io::DumpJson(features::PipelineToJson(p)); })
      .def_property_readonly("fitted", &Pipeline::fitted)
      .def_property_readonly("learns", &Pipeline::learns)
      .def_property_readonly("input_channels",
                             [](const Pipeline& p) { return NamesOf(Fitted(p).input_channels()); })
      .def_property_readonly("output_channels",
                             [](const Pipeline& p) { return NamesOf(Fitted(p).output_channels()); })
      .def_property_readonly(
          "latency", [](const Pipeline& p) { return Fitted(p).latency(); },
          "Frames between an input frame and its streamed output, at most.")
      .def("__len__", &Pipeline::size);

  py::class_<StreamingPipeline>(m, "StreamingPipeline", R"(A fitted pipeline run one frame
at a time: the frames of a whole sequence equal Pipeline.transform's bit for
bit.)")
      .def(py::init([](const Pipeline& p, std::optional<double> rate_hz) {
             return std::make_unique<StreamingPipeline>(Fitted(p), rate_hz);
           }),
           py::arg("pipeline"), py::arg("rate_hz") = py::none(), py::keep_alive<1, 2>())
      .def(
          "push",
          [](StreamingPipeline& s, double time, const FramesArray& frame) {
            const features::StreamOutput o = s.Push(
                time, std::span<const double>(frame.data(), static_cast<size_t>(frame.size())));
            return py::make_tuple(ToNumpy(Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(
                                      o.times.data(), static_cast<Eigen::Index>(o.times.size())))),
                                  ToNumpy(FrameMatrix(o.frames)));
          },
          py::arg("time"), py::arg("frame"),
          "Adds one frame taken at `time` (s); returns (times, frames) it completes.")
      .def(
          "finish",
          [](StreamingPipeline& s) {
            const features::StreamOutput o = s.Finish();
            return py::make_tuple(ToNumpy(Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(
                                      o.times.data(), static_cast<Eigen::Index>(o.times.size())))),
                                  ToNumpy(FrameMatrix(o.frames)));
          },
          "Ends the sequence: (times, frames) of the rest; ready for a new sequence.")
      .def("reset", &StreamingPipeline::Reset)
      .def_property_readonly("latency", &StreamingPipeline::latency);
}

}  // namespace apprentice::python
