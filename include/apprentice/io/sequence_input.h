// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The sequences a model command reads: from a dataset folder (one stream of
/// each demonstration), a folder of CSV files without dataset.json, or one CSV
/// file (one sequence per file; a `time` first column is not a value), and
/// their symbols for discrete emissions.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "apprentice/core/dataset.h"
#include "apprentice/core/reporter.h"
#include "apprentice/core/time_series.h"
#include "apprentice/models/emissions_discrete.h"

namespace apprentice::io {

/// Loaded sequences, with what errors need to name them.
struct SequenceInput {
  std::string path;
  bool folder = false;
  std::optional<Dataset> dataset;
  std::vector<FrameMatrix> owned;  ///< Plain CSVs.
  std::vector<std::string> ids;    ///< Demonstration ids, or CSV names without .csv.
  std::vector<ConstFramesView> views;
  std::vector<std::string> files;  ///< Per sequence: the CSV, for error messages.
  Eigen::Index columns = 0;
  std::string described;  ///< "the channels of stream glove" / "the columns of x.csv".
  int64_t frames = 0;
};

/// The stream to use: `requested`, or the primary (first) stream.
/// @throws InvalidArgument naming the streams there are.
const StreamDefinition& FindStream(const Dataset& dataset, const std::string& requested);

/// Loads `path`. `stream` picks a dataset's stream (empty: the primary one)
/// and is refused for CSV input; CSV folders are read in sorted name order
/// (*.csv, *.csv.gz, not *.labels.csv), every file with the same columns.
/// @throws InputError naming the file (and line) at fault; InvalidArgument
///   for a --stream without a dataset.
SequenceInput LoadSequenceInput(const std::string& path, const std::string& stream,
                                Reporter* reporter = nullptr);

/// Sequence k's one column as symbols: whole numbers >= 0, NaN = missing (-1).
/// @throws InputError at the CSV line of a value that is no symbol, or for
///   more than one column.
std::vector<std::vector<int32_t>> SymbolSequences(const SequenceInput& in);
/// Every column as symbols (one channel per column), as above.
std::vector<models::SymbolMatrix> SymbolMatrices(const SequenceInput& in);

}  // namespace apprentice::io
