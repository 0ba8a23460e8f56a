// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/sequence_input.h"
#include "apprentice/io/sharded_input.h"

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
  return LoadSequenceInput(path, stream, reporter, ReadRange());
}

SequenceInput LoadSequenceInput(const std::string& path, const std::string& stream,
                                Reporter* reporter, const ReadRange& range) {
  SequenceInput in;
  in.path = path;
  std::error_code ec;
  in.folder = fs::is_directory(path, ec);
  // Sequences outside [begin, end) are not read (a sharded distributed run).
  size_t begin = 0, end = 0;
  auto read_range = [&](size_t count) {
    const auto r = range ? range(count) : std::pair<size_t, size_t>(0, count);
    begin = std::min(r.first, count);
    end = std::clamp(r.second, begin, count);
  };
  if (in.folder && fs::exists(fs::path(path) / kDatasetIndexFile, ec)) {
    const DatasetIndex index = ReadDatasetIndex(path);
    read_range(index.demonstrations.size());
    const bool all = begin == 0 && end == index.demonstrations.size();
    if (all) {
      in.dataset = LoadDataset(path, {.reporter = reporter});
    } else {
      // The index alone validates the definitions; these demonstrations'
      // files are loaded and checked here, the others on their own ranks.
      DatasetIndex part = index;
      part.demonstrations.assign(index.demonstrations.begin() + static_cast<std::ptrdiff_t>(begin),
                                 index.demonstrations.begin() + static_cast<std::ptrdiff_t>(end));
      if (!part.demonstrations.empty()) {
        in.dataset = LoadIndexedDataset(path, std::move(part), {.reporter = reporter});
      }
    }
    // A rank without demonstrations of its own still names the stream.
    const Dataset definitions(index.name, index.streams, index.levels, {});
    const StreamDefinition& def = FindStream(in.dataset ? *in.dataset : definitions, stream);
    in.columns = static_cast<Eigen::Index>(def.channels.size());
    for (size_t k = 0; k < index.demonstrations.size(); ++k) {
      const DemonstrationEntry& entry = index.demonstrations[k];
      in.ids.push_back(entry.id);
      if (k >= begin && k < end) {
        const FrameMatrix& f = (*in.dataset)[k - begin].stream(def.name).frames();
        in.views.emplace_back(f.data(), f.rows(), f.cols());
      } else {
        in.views.emplace_back(nullptr, 0, in.columns);
      }
      std::string file = path;
      for (const auto& [name, sf] : entry.streams) {
        if (name == def.name) file = (fs::path(path) / sf.file).string();
      }
      in.files.push_back(std::move(file));
    }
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
    read_range(files.size());
    in.owned.resize(files.size());
    for (size_t k = 0; k < files.size(); ++k) {
      const std::string& file = files[k];
      in.ids.push_back(CsvStem(fs::path(file).filename().string()));
      in.files.push_back(file);
      // The first file gives the columns every file must have.
      if (k != 0 && (k < begin || k >= end)) continue;
      NumericTable table = ParseNumericCsv(ReadInputFile(file), file);
      const auto cols = static_cast<Eigen::Index>(table.header.size());
      if (k == 0) {
        in.columns = cols;
      } else if (cols != in.columns) {
        ThrowInputError(Location{.file = file, .line = 1, .column = 1},
                        fmt::format("{} value columns, expected {} (as in {})", cols, in.columns,
                                    files.front()));
      }
      if (k >= begin && k < end) in.owned[k] = std::move(table.values);
    }
    for (size_t k = 0; k < files.size(); ++k) {
      if (k >= begin && k < end) {
        in.views.emplace_back(in.owned[k].data(), in.owned[k].rows(), in.owned[k].cols());
      } else {
        in.views.emplace_back(nullptr, 0, in.columns);
      }
    }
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
