// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// A user's own recordings in and out of an information system (issue 21):
/// ImportInformationSystem turns a labelled dataset (docs/formats.md section 1)
/// into the tree `pbd generate` writes, through InformationSystemWriter, and
/// ExportInformationSystem writes a tree back as a plain labelled dataset
/// plus catalogue.json, so that importing the export gives the same tree
/// (docs/formats.md section 11.18, docs/pbd.md "Your own recordings").

#include <cstdint>
#include <string>

#include "apprentice/core/reporter.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/primitives/calibration.h"

namespace apprentice::pbd {

/// Where ImportInformationSystem finds what it needs in the dataset.
struct ImportOptions {
  /// The label level of the operations: one row of its label file is one
  /// step (two adjacent rows of "G" are a grasp and a regrasp).
  std::string operation_level = "operation";
  /// The label level naming a recording's process ("G-PW-P" over the
  /// recording). Optional: used when the dataset has it, unless
  /// `require_process_level` (an explicit --process-level).
  std::string process_level = "process";
  bool require_process_level = false;
  /// The label level of the locations (area names of the catalogue's
  /// workbench); a step's location is the label at its first frame. Used when
  /// the dataset has it; otherwise metadata "locations" ("L1-L3-L2", one per
  /// step), otherwise "" (unknown).
  std::string location_level = "location";
  /// The object of recordings without metadata "object" ("" = none: every
  /// recording must name its object). A recording naming another object is
  /// refused.
  std::string object;
  /// `index_file` for messages: the dataset.json the index was read from, or
  /// "" when the index was built in memory (InitDataset); problems of the
  /// index are then reported at the recording's first stream file.
  std::string index_file;
  Reporter* reporter = nullptr;  ///< Progress "loading"; called from this thread.
};

/// What an import or an export wrote.
struct ImportSummary {
  int64_t objects = 0;
  int64_t operation_demonstrations = 0;
  int64_t processes = 0;
  int64_t frames = 0;
};

/// Imports the dataset at `dir` (indexed by `index`: ReadDatasetIndex, or
/// InitDataset for a folder without dataset.json) into a new information
/// system at `root`, with the objects of `catalogue` that have recordings, in
/// catalogue order, and primitives extracted with `config`:
/// - a recording's object is its metadata "object", else `options.object`;
/// - it is a process when its process label or its metadata "process" names
///   one (which must be one of the object's processes; both must agree) or
///   when it has several operation segments; else an operation demonstration
///   of its one segment (metadata "operation", when present, must agree);
/// - its truth is its operation segments (start and end at their frames'
///   times) with their locations; a process folder is named by these steps
///   and the suffix: the id less a leading "<object>-proc-", characters other
///   than letters, digits, '-' and '_' replaced by '_', made unique with
///   "-2", "-3" ...;
/// - every metadata entry is carried into recording.json and dataset.json.
/// Every recording is checked before anything is written; the tree appears
/// only when complete (InformationSystemWriter).
/// @throws InputError naming every problem (file:line:column for a label row,
///   file:/pointer for the index): a recording with no operation segment, a
///   label not among its object's operations, an unknown or missing object,
///   a process not among the object's, an unknown area, an id that is not
///   a plain folder name or is repeated, an absent level given explicitly;
///   the errors of LoadDataset; InvalidArgument as
///   InformationSystemWriter::Create (an existing ROOT).
ImportSummary ImportInformationSystem(const std::string& root, const std::string& dir,
                                      const io::DatasetIndex& index, const Catalogue& catalogue,
                                      const primitives::PrimitiveConfig& config,
                                      const ImportOptions& options = {});

/// Writes the information system at `root` (OpenInformationSystem) as a plain
/// labelled dataset at `dir` through one io::FolderTransaction: per recording
/// of its dataset.json `<id>.<stream>.csv` (the raw streams, byte for byte),
/// `<id>.operation.labels.csv` (the truth in frames) and, when a step has a
/// location, `<id>.location.labels.csv` (the same frames, area names), then
/// dataset.json (the same metadata, levels "operation" and "location") and
/// catalogue.json (ToJson of the tree's catalogue). `dir` must not exist or
/// be empty.
/// @throws InputError as OpenInformationSystem and for a tree without
///   recordings or a recording without truth on its frames; InvalidArgument
///   for an existing `dir`; IoError.
ImportSummary ExportInformationSystem(const std::string& root, const std::string& dir);

}  // namespace apprentice::pbd
