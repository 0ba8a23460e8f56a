// SPDX-License-Identifier: Apache-2.0
// apprentice.Dataset: the core data model (core/dataset.h) built from numpy
// arrays and lengths or loaded from a dataset folder (io/dataset_io.h), with
// its frames handed to numpy as read-only views (no copy) and its folds.

#include <pybind11/stl.h>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/dataset.h"
#include "apprentice/core/error.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/json.h"
#include "arrays.h"

namespace apprentice::python {
namespace {

// Channel names: given, or x0, x1, ... (as `hmm sample` names them).
std::vector<Channel> MakeChannels(const std::optional<std::vector<std::string>>& names,
                                  Eigen::Index columns) {
  std::vector<Channel> out;
  if (names && static_cast<Eigen::Index>(names->size()) != columns) {
    throw InvalidArgument(fmt::format("channels has {} names, expected one per column of X ({})",
                                      names->size(), columns));
  }
  for (Eigen::Index c = 0; c < columns; ++c) {
    out.push_back({names ? (*names)[static_cast<size_t>(c)] : fmt::format("x{}", c), ""});
  }
  return out;
}

template <class T>
void CheckPerSequence(const std::optional<std::vector<T>>& v, size_t n, const char* what) {
  if (v && v->size() != n) {
    throw InvalidArgument(
        fmt::format("{} has {} entries, expected one per sequence ({})", what, v->size(), n));
  }
}

struct ArraysArguments {
  std::optional<std::vector<std::string>> channels;
  double rate_hz = 100.0;
  std::string stream, name;
  std::optional<std::vector<std::string>> ids, subjects;
  std::optional<std::vector<std::optional<int32_t>>> trials;
  std::optional<std::vector<std::map<std::string, std::string>>> metadata;
  std::map<std::string, py::array> labels;
  std::map<std::string, std::vector<std::string>> vocabularies;
};

std::shared_ptr<Dataset> FromArrays(const py::object& data, const Lengths& lengths,
                                    const ArraysArguments& a) {
  const FramesArray x = AsFrames(data);
  const std::vector<ConstFramesView> views = SplitFrames(x, lengths).views;
  const std::vector<Channel> channels = MakeChannels(a.channels, Columns(x));
  CheckPerSequence(a.ids, views.size(), "ids");
  CheckPerSequence(a.subjects, views.size(), "subjects");
  CheckPerSequence(a.trials, views.size(), "trials");
  CheckPerSequence(a.metadata, views.size(), "metadata");
  std::map<std::string, LabelVocabulary> vocabularies;
  std::map<std::string, std::vector<ConstFramesView>> unused;
  std::map<std::string, IntArray> label_arrays;
  for (const auto& [level, array] : a.labels) {
    IntArray ids = IntArray::ensure(array);
    if (!ids || ids.ndim() != 1 || ids.shape(0) != x.shape(0)) {
      throw InvalidArgument(fmt::format(
          "labels[{}]: expected a 1-D integer array with one label id per row of X (-1 = none)",
          QuoteFound(level)));
    }
    const auto names = a.vocabularies.find(level);
    if (names == a.vocabularies.end()) {
      // Ids without names: the vocabulary "0", "1", ... up to the largest id.
      int32_t top = -1;
      for (py::ssize_t k = 0; k < ids.shape(0); ++k) top = std::max(top, ids.data()[k]);
      std::vector<std::string> generated;
      for (int32_t k = 0; k <= top; ++k) generated.push_back(std::to_string(k));
      vocabularies.emplace(level, LabelVocabulary(generated));
    } else {
      vocabularies.emplace(level, LabelVocabulary(names->second));
    }
    label_arrays.emplace(level, ids);
  }
  for (const auto& [level, names] : a.vocabularies) {
    if (!vocabularies.contains(level)) vocabularies.emplace(level, LabelVocabulary(names));
  }
  std::vector<Demonstration> demos;
  Eigen::Index row = 0;
  for (size_t k = 0; k < views.size(); ++k) {
    Demonstration d;
    d.id = a.ids ? (*a.ids)[k] : fmt::format("seq{:04d}", k);
    if (a.subjects) d.subject = (*a.subjects)[k];
    if (a.trials) d.trial = (*a.trials)[k];
    if (a.metadata) d.metadata = (*a.metadata)[k];
    d.streams.emplace_back(a.stream,
                           TimeSeries::WithRate(FrameMatrix(views[k]), channels, a.rate_hz));
    for (const auto& [level, ids] : label_arrays) {
      const int32_t* at = ids.data() + row;
      d.labels.emplace(level, LabelTrack(std::vector<int32_t>(at, at + views[k].rows())));
    }
    row += views[k].rows();
    demos.push_back(std::move(d));
  }
  return std::make_shared<Dataset>(a.name,
                                   std::vector<StreamDefinition>{{a.stream, channels, a.rate_hz}},
                                   std::move(vocabularies), std::move(demos));
}

const TimeSeries& StreamOf(const Dataset& d, size_t i, const std::optional<std::string>& stream) {
  if (i >= d.size()) {
    throw InvalidArgument(
        fmt::format("demonstration {} out of range: the dataset has {}", i, d.size()));
  }
  return stream ? d[i].stream(*stream) : d[i].primary_stream();
}

}  // namespace

const Dataset& DatasetOf(const py::handle& dataset) { return *dataset.cast<DatasetPtr>(); }

void BindDataset(py::module_& m) {
  py::class_<Dataset, DatasetPtr>(m, "Dataset", R"(An immutable, validated collection of
demonstrations (core/dataset.h): streams of frames with their channels, label
tracks per level, subject, trial and metadata.)")
      .def_static(
          "from_arrays",
          [](const py::object& x, Lengths lengths, std::optional<std::vector<std::string>> channels,
             double rate_hz, std::string stream, std::optional<std::vector<std::string>> ids,
             std::optional<std::vector<std::string>> subjects,
             std::optional<std::vector<std::optional<int32_t>>> trials,
             std::optional<std::vector<std::map<std::string, std::string>>> metadata,
             std::map<std::string, py::array> labels,
             std::map<std::string, std::vector<std::string>> vocabularies, std::string name) {
            return FromArrays(x, lengths,
                              ArraysArguments{channels, rate_hz, stream, name, ids, subjects,
                                              trials, metadata, labels, vocabularies});
          },
          py::arg("X"), py::arg("lengths") = py::none(), py::kw_only(),
          py::arg("channels") = py::none(), py::arg("rate_hz") = 100.0,
          py::arg("stream") = "signal", py::arg("ids") = py::none(),
          py::arg("subjects") = py::none(), py::arg("trials") = py::none(),
          py::arg("metadata") = py::none(), py::arg("labels") = std::map<std::string, py::array>{},
          py::arg("vocabularies") = std::map<std::string, std::vector<std::string>>{},
          py::arg("name") = "dataset",
          R"(One demonstration per sequence of X (sequences concatenated along axis 0,
split by `lengths`), one stream `stream` at `rate_hz` with `channels` (default
x0, x1, ...); ids default seq0000, seq0001, ...; `labels` maps a level to one
label id per row of X (-1 = unlabelled) named by `vocabularies[level]`
(default "0", "1", ...). The frames are copied into the dataset.)")
      .def_static(
          "load",
          [](const std::string& path) {
            py::gil_scoped_release release;
            return std::make_shared<Dataset>(io::LoadDataset(path));
          },
          py::arg("path"),
          "Loads a dataset folder (dataset.json); every bad file is reported with its position.")
      .def(
          "save",
          [](const Dataset& d, const std::string& path, bool overwrite) {
            py::gil_scoped_release release;
            io::SaveDatasetFolder(d, path, {.overwrite = overwrite});
          },
          py::arg("path"), py::kw_only(), py::arg("overwrite") = false,
          "Writes the dataset folder atomically (the whole folder or nothing).")
      .def("__len__", &Dataset::size)
      .def_property_readonly("name", &Dataset::name)
      .def_property_readonly("ids",
                             [](const Dataset& d) {
                               std::vector<std::string> out;
                               for (const auto& x : d.demonstrations()) out.push_back(x.id);
                               return out;
                             })
      .def_property_readonly(
          "subjects",
          [](const Dataset& d) {
            std::vector<std::string> out;
            for (const auto& x : d.demonstrations()) out.push_back(x.subject);
            return out;
          },
          "Each demonstration's subject (\"\" = unknown).")
      .def_property_readonly("trials",
                             [](const Dataset& d) {
                               std::vector<std::optional<int32_t>> out;
                               for (const auto& x : d.demonstrations()) out.push_back(x.trial);
                               return out;
                             })
      .def_property_readonly(
          "streams",
          [](const Dataset& d) {
            std::vector<py::tuple> out;
            for (const auto& s : d.streams()) {
              std::vector<std::string> names;
              for (const auto& c : s.channels) names.push_back(c.name);
              out.push_back(py::make_tuple(s.name, names, s.rate_hz));
            }
            return out;
          },
          "(name, channel names, declared rate or None) per stream, the primary one first.")
      .def_property_readonly("levels",
                             [](const Dataset& d) {
                               std::vector<std::string> out;
                               for (const auto& [level, v] : d.vocabularies()) out.push_back(level);
                               return out;
                             })
      .def(
          "vocabulary",
          [](const Dataset& d, const std::string& level) { return d.vocabulary(level).names(); },
          py::arg("level"))
      .def(
          "metadata",
          [](const Dataset& d, size_t i) {
            StreamOf(d, i, std::nullopt);
            return d[i].metadata;
          },
          py::arg("i"))
      .def(
          "frames",
          [](const py::object& self, size_t i, std::optional<std::string> stream) {
            const FrameMatrix& f = StreamOf(DatasetOf(self), i, stream).frames();
            // A read-only view kept alive by the dataset (no copy).
            py::array out(py::dtype::of<double>(), {f.rows(), f.cols()}, f.data(), self);
            py::detail::array_proxy(out.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
            return out;
          },
          py::arg("i"), py::arg("stream") = py::none(),
          "Frames of demonstration i (T x D, read-only, no copy); stream None = the primary one.")
      .def(
          "times",
          [](const Dataset& d, size_t i, std::optional<std::string> stream) {
            const TimeSeries& s = StreamOf(d, i, stream);
            Eigen::VectorXd t(s.num_frames());
            for (int64_t k = 0; k < s.num_frames(); ++k) t(k) = s.Time(k);
            return ToNumpy(t);
          },
          py::arg("i"), py::arg("stream") = py::none(), "Frame times in seconds.")
      .def(
          "labels",
          [](const Dataset& d, size_t i, const std::string& level) -> py::object {
            StreamOf(d, i, std::nullopt);
            d.vocabulary(level);
            const LabelTrack* t = d[i].FindLabels(level);
            if (t == nullptr) return py::none();
            return ToNumpy(t->labels());
          },
          py::arg("i"), py::arg("level"),
          "Label ids per frame at `level` (-1 = unlabelled), or None without a track.")
      .def(
          "arrays",
          [](const Dataset& d, std::optional<std::string> stream) {
            Eigen::Index rows = 0, cols = 0;
            std::vector<int64_t> lengths;
            for (size_t i = 0; i < d.size(); ++i) {
              const FrameMatrix& f = StreamOf(d, i, stream).frames();
              rows += f.rows(), cols = f.cols();
              lengths.push_back(f.rows());
            }
            FrameMatrix x(rows, cols);
            Eigen::Index at = 0;
            for (size_t i = 0; i < d.size(); ++i) {
              const FrameMatrix& f = StreamOf(d, i, stream).frames();
              x.middleRows(at, f.rows()) = f;
              at += f.rows();
            }
            return py::make_tuple(ToNumpy(std::move(x)), lengths);
          },
          py::arg("stream") = py::none(),
          "(X, lengths): every demonstration's frames concatenated, for the estimators.")
      .def(
          "folds",
          [](const Dataset& d, const std::string& protocol, uint64_t seed,
             const std::string& stratify_by) {
            std::vector<py::tuple> out;
            for (const Fold& f :
                 MakeFolds(d, protocol, {.seed = seed, .stratify_by = stratify_by})) {
              out.push_back(py::make_tuple(f.name, f.train, f.test));
            }
            return out;
          },
          py::arg("protocol"), py::kw_only(), py::arg("seed") = 0, py::arg("stratify_by") = "class",
          "(name, train indices, test indices) per fold of louo, loso or kfold:K (MakeFolds).")
      .def(
          "filter",
          [](const Dataset& d, std::optional<std::string> subject,
             std::map<std::string, std::string> metadata,
             std::optional<std::pair<std::string, std::string>> has_label) {
            DemonstrationFilter f{.subject = subject, .metadata = {}, .has_label = has_label};
            for (const auto& kv : metadata) f.metadata.push_back(kv);
            return d.Filter(f);
          },
          py::kw_only(), py::arg("subject") = py::none(),
          py::arg("metadata") = std::map<std::string, std::string>{},
          py::arg("has_label") = py::none(),
          "Indices of the demonstrations passing every criterion given.")
      .def(
          "subset",
          [](const Dataset& d, const std::vector<size_t>& indices) {
            for (const size_t i : indices) StreamOf(d, i, std::nullopt);
            return std::make_shared<Dataset>(d.Subset(indices));
          },
          py::arg("indices"))
      .def(
          "summary",
          [](const Dataset& d) {
            return JsonToPython(io::DumpJson(io::DatasetSummaryToJson(Summarize(d))));
          },
          "What `apprentice dataset check --json` says of it.")
      .def("__repr__", [](const Dataset& d) {
        return fmt::format("<apprentice.Dataset {}: {} demonstrations>", d.name(), d.size());
      });
}

}  // namespace apprentice::python
