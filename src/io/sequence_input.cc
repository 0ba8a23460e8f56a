// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/sequence_input.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/csv.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"

namespace apprentice::io {
namespace {

namespace fs = std::filesystem;

bool IsCsvName(const std::string& name) {
  const bool csv = name.ends_with(".csv") || name.ends_with(".csv.gz");
  return csv && !name.ends_with(".labels.csv") && !name.ends_with(".labels.csv.gz");
}

std::string CsvStem(const std::string& name) {
  return name.substr(0, name.size() - (name.ends_with(".gz") ? 7 : 4));
}

// One symbol from a CSV value: a whole number >= 0, or missing (NaN -> -1).
int32_t Symbol(double v, const SequenceInput& in, size_t k, Eigen::Index t, Eigen::Index c) {
  if (std::isnan(v)) return -1;
  if (!(v >= 0.0 && v < 2147483647.0 && v == std::floor(v))) {
    // Frame t is CSV line t + 2 (after the header).
    ThrowInputError(
        Location{.file = in.files[k], .line = static_cast<int64_t>(t) + 2},
        fmt::format("value {} in value column {}, expected a symbol: a whole number >= 0 (empty "
                    "or nan = missing)",
                    v, c + 1));
  }
  return static_cast<int32_t>(v);
}

}  // namespace

const StreamDefinition& FindStream(const Dataset& dataset, const std::string& requested) {
  if (requested.empty()) return dataset.streams().front();
  std::string names;
  for (const auto& s : dataset.streams()) {
    if (s.name == requested) return s;
    names += (names.empty() ? "" : ", ") + s.name;
  }
  throw InvalidArgument(
      fmt::format("--stream {}: no such stream, expected one of: {}", requested, names));
}

SequenceInput LoadSequenceInput(const std::string& path, const std::string& stream,
                                Reporter* reporter) {
  SequenceInput in;
  in.path = path;
  std::error_code ec;
  in.folder = fs::is_directory(path, ec);
  if (in.folder && fs::exists(fs::path(path) / kDatasetIndexFile, ec)) {
    in.dataset = LoadDataset(path, {.reporter = reporter});
    const StreamDefinition& def = FindStream(*in.dataset, stream);
    const DatasetIndex index = ReadDatasetIndex(path);
    for (size_t k = 0; k < in.dataset->size(); ++k) {
      const Demonstration& demo = (*in.dataset)[k];
      const FrameMatrix& f = demo.stream(def.name).frames();
      in.ids.push_back(demo.id);
      in.views.emplace_back(f.data(), f.rows(), f.cols());
      std::string file = path;
      for (const auto& [name, sf] : index.demonstrations[k].streams) {
        if (name == def.name) file = (fs::path(path) / sf.file).string();
      }
      in.files.push_back(std::move(file));
    }
    in.columns = static_cast<Eigen::Index>(def.channels.size());
    in.described = fmt::format("the channels of stream {}", def.name);
  } else {
    if (!stream.empty()) {
      throw InvalidArgument(fmt::format(
          "--stream {}: {} is not a dataset folder, expected --stream only with a dataset.json",
          stream, path));
    }
    std::vector<std::string> files;
    if (in.folder) {
      for (const auto& entry : fs::directory_iterator(path, ec)) {
        const std::string name = entry.path().filename().string();
        if (entry.is_regular_file() && IsCsvName(name)) files.push_back(entry.path().string());
      }
      std::sort(files.begin(), files.end());
      if (files.empty()) {
        ThrowInputError(Location{.file = path},
                        "no CSV files (*.csv, *.csv.gz) and no dataset.json, expected one of them");
      }
    } else {
      files.push_back(path);
    }
    for (const auto& file : files) {
      NumericTable table = ParseNumericCsv(ReadInputFile(file), file);
      const auto cols = static_cast<Eigen::Index>(table.header.size());
      if (in.owned.empty()) {
        in.columns = cols;
      } else if (cols != in.columns) {
        ThrowInputError(Location{.file = file, .line = 1, .column = 1},
                        fmt::format("{} value columns, expected {} (as in {})", cols, in.columns,
                                    files.front()));
      }
      in.owned.push_back(std::move(table.values));
      in.ids.push_back(CsvStem(fs::path(file).filename().string()));
      in.files.push_back(file);
    }
    for (const auto& f : in.owned) in.views.emplace_back(f.data(), f.rows(), f.cols());
    in.described = in.folder ? fmt::format("the columns of the CSV files in {}", path)
                             : fmt::format("the columns of {}", path);
  }
  for (const auto& v : in.views) in.frames += v.rows();
  return in;
}

std::vector<std::vector<int32_t>> SymbolSequences(const SequenceInput& in) {
  if (in.columns != 1) {
    ThrowInputError(Location{.file = in.files.front(), .line = 1},
                    fmt::format("{} value columns, expected 1 (one symbol per frame)", in.columns));
  }
  std::vector<std::vector<int32_t>> out;
  for (size_t k = 0; k < in.views.size(); ++k) {
    std::vector<int32_t> s(static_cast<size_t>(in.views[k].rows()));
    for (Eigen::Index t = 0; t < in.views[k].rows(); ++t)
      s[static_cast<size_t>(t)] = Symbol(in.views[k](t, 0), in, k, t, 0);
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<models::SymbolMatrix> SymbolMatrices(const SequenceInput& in) {
  std::vector<models::SymbolMatrix> out;
  for (size_t k = 0; k < in.views.size(); ++k) {
    models::SymbolMatrix m(in.views[k].rows(), in.views[k].cols());
    for (Eigen::Index t = 0; t < m.rows(); ++t) {
      for (Eigen::Index c = 0; c < m.cols(); ++c) m(t, c) = Symbol(in.views[k](t, c), in, k, t, c);
    }
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace apprentice::io
