// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The information system of seed 003 section 3.2.1 (Fig. 2, Fig. 12) as a folder
/// tree: per object its specification, per operation the demonstrations
/// (one file per primitive variable), the models and a calibration file; the
/// processes in folders whose names are their ground truth; a configuration
/// folder per object. `apprentice pbd generate` writes the tree with
/// InformationSystemWriter; `pbd train|segment|classify|evaluate` open it
/// with OpenInformationSystem and read recordings with ReadRecordingFolder.
///
/// Layout (version 1; docs/formats.md, "The pbd information system"):
/// @code
///   ROOT/
///     information-system.json  {"format": "apprentice-pbd", "version": 1, "objects": [...],
///                               "generator": {...} (optional)}
///     workbench.json           Workbench (ToJson)
///     primitives.json          primitives::PrimitiveConfig (primitives::WriteConfig)
///     dataset.json             a dataset index of every raw recording (io::LoadDataset reads it)
///     <object>/
///       object.json            ObjectSpec (ToJson)
///       configuration/         written by training (confusion.json, settings.json)
///       <OP>/                  one per operation code of object.json
///         calibration.json     the operation's section 3.3 offline calibration vector
///         models/              written by training
///         demonstrations/<id>/ a recording folder (below)
///       processes/<ProcessFolderName>/  a recording folder
/// @endcode
/// A recording folder holds `<stream>.csv` for every raw stream (glove.csv,
/// tracker.csv), `<variable>.csv` for every name of RecordingVariables(
/// primitives.json's streams) (primitive files), hand.csv (only with the
/// position sensor: primitives::Sensors), recording.json (id, subject, time span,
/// metadata), truth.json (timed TruthSegments) and, when written by
/// InformationSystemWriter with a known truth, operation.labels.csv (the
/// truth in frames, for dataset.json).

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apprentice/core/demonstration.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/reporter.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/folder_transaction.h"
#include "apprentice/io/json.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/pbd/recording.h"
#include "apprentice/primitives/calibration.h"

namespace apprentice::pbd {

inline constexpr std::string_view kInformationSystemFormat = "apprentice-pbd";
inline constexpr int kInformationSystemVersion = 1;
inline constexpr std::string_view kInformationSystemFile = "information-system.json";

// ---------------------------------------------------------------------------
// Files of a recording folder

/// The primitive files of every recording folder: primitives::VariableNames()
/// in order, then "demo_long".
const std::vector<std::string>& RecordingVariables();
/// The primitive files of a set-up: primitives::ExtractedVariables(streams),
/// then "demo_long" (RecordingVariables() when every sensor is present).
std::vector<std::string> RecordingVariables(const primitives::StreamOptions& streams);

/// The vocabulary of a primitive file: primitives::VariableVocabulary, or for
/// demo_long primitives::DemoLongVocabulary of primitives::MergedVariables(streams)
/// (`streams.demo_long_variables` whose sensors are present).
/// @throws InvalidArgument for an unknown variable.
LabelVocabulary PrimitiveFileVocabulary(std::string_view variable,
                                        const primitives::StreamOptions& streams);

/// A primitive file `<variable>.csv`: header `time,symbol`, one row per
/// primitive change, time in seconds in the shortest form that reads back
/// bit-exactly (fmt `{}`), the symbol's name unquoted; LF line ends.
/// @throws InvalidArgument for a non-finite or decreasing time, an id outside
///   the vocabulary, sizes that differ, or a symbol name that would not read
///   back as one plain field (a ',', a '"', a line break, blanks at its ends).
std::string FormatPrimitiveFile(const SymbolSequence& sequence, const LabelVocabulary& vocabulary);
/// Parses a primitive file (UTF-8, BOM skipped, LF or CRLF, trailing blank
/// lines ignored).
/// @throws InputError at file:line:column, expected versus found, for: bad
///   encoding, an empty file, a header other than time,symbol, a row with
///   another number of fields, a missing, non-numeric or non-finite time, a
///   time below the previous one, an empty or unknown symbol (the message
///   names the closest vocabulary entries), a blank line followed by rows.
SymbolSequence ParsePrimitiveFile(std::string_view text, const std::string& file,
                                  const LabelVocabulary& vocabulary);
/// Reads `path` (plain or gzip) with ParsePrimitiveFile. @throws InputError.
SymbolSequence ReadPrimitiveFile(const std::string& path, const LabelVocabulary& vocabulary);

/// The hand (wrist tracker) coordinates at every step (seed 003 section 3.2.1: "a
/// file with the cartesian coordinates of the hand at each timestep").
struct HandTrack {
  std::vector<double> times;  ///< Seconds, strictly increasing.
  std::vector<Eigen::Vector3d> positions;
};

/// hand.csv: header `time,x,y,z`, one row per step, shortest round-trip numbers.
/// @throws InvalidArgument for sizes that differ, non-finite values or times
///   that do not increase.
std::string FormatHandFile(std::span<const double> times,
                           std::span<const Eigen::Vector3d> positions);
/// @throws InputError at file:line:column for the same text problems as
///   ParsePrimitiveFile, a header other than time,x,y,z, a missing or
///   non-finite value, a time not after the previous one.
HandTrack ParseHandFile(std::string_view text, const std::string& file);
HandTrack ReadHandFile(const std::string& path);

/// truth.json: `{"format": "apprentice-pbd-truth", "version": 1, "segments":
/// [{"operation", "location", "start_s", "end_s"}...]}`.
/// @throws InvalidArgument for an empty code, a non-finite time, an end
///   before its start or starts that decrease.
std::string FormatTruthFile(std::span<const TruthSegment> truth);
/// @throws InputError at file:line:column (syntax) or file:/pointer.
std::vector<TruthSegment> ParseTruthFile(std::string_view text, const std::string& file);
std::vector<TruthSegment> ReadTruthFile(const std::string& path);

/// recording.json: who and when, without the data.
struct RecordingInfo {
  std::string id;       ///< The demonstration's id (unique in the information system).
  std::string subject;  ///< "" = unknown.
  double start_s = 0;   ///< PrimitiveRecording::start_s.
  double end_s = 0;     ///< PrimitiveRecording::end_s.
  std::map<std::string, std::string> metadata;  ///< object, operation or process, locations ...

  friend bool operator==(const RecordingInfo&, const RecordingInfo&) = default;
};

/// `{"format": "apprentice-pbd-recording", "version": 1, "id", "subject",
/// "start_s", "end_s", "metadata": {...}}`. @throws InvalidArgument for an
/// empty id, non-finite times or end_s < start_s.
std::string FormatRecordingInfo(const RecordingInfo& info);
/// @throws InputError at file:line:column (syntax) or file:/pointer.
RecordingInfo ParseRecordingInfo(std::string_view text, const std::string& file);
RecordingInfo ReadRecordingInfo(const std::string& path);

/// Writes the recording folder `dir` (created if missing) of one raw
/// demonstration: `<stream>.csv` for every stream, then, after
/// primitives::ExtractPrimitives + SampleHand + ToRecording with `config`,
/// every primitive file, hand.csv, recording.json and truth.json -- each file
/// atomically (io::WriteFileAtomically).
/// @throws InvalidArgument for an empty id, a stream name that is not a
///   plain file name (letters, digits, '_', '-', '.', not starting with '.'
///   or '-') or that is "hand", "truth", "recording" or a variable's name, an
///   invalid truth; as ExtractPrimitives; IoError when a write fails.
void WriteRecordingFolder(const std::string& dir, const Demonstration& raw,
                          const std::vector<TruthSegment>& truth,
                          const primitives::PrimitiveConfig& config);

/// The recogniser's view of a recording folder: the primitive files of
/// `variables` (vocabularies from `config`), hand.csv and recording.json.
/// Equal to ToRecording of the demonstration the folder was written from.
/// @throws InputError naming every bad or missing file (all are checked
///   before throwing); InvalidArgument for an unknown variable.
PrimitiveRecording ReadRecordingFolder(const std::string& dir,
                                       std::span<const std::string> variables,
                                       const primitives::PrimitiveConfig& config);

// ---------------------------------------------------------------------------
// The whole tree

/// One recording folder of the tree.
struct RecordingEntry {
  std::string folder;   ///< Path of the recording folder (ROOT/...).
  std::string id;       ///< From recording.json.
  std::string subject;  ///< From recording.json.
};

/// One operation folder.
struct OperationEntry {
  std::string code;
  std::string folder;                          ///< ROOT/<object>/<OP>.
  std::string models_folder;                   ///< ROOT/<object>/<OP>/models (may not exist yet).
  std::vector<RecordingEntry> demonstrations;  ///< Sorted by folder name.
};

/// One process folder.
struct ProcessEntry {
  RecordingEntry recording;
  std::string folder_name;         ///< "G@L1-PW@L3-P@L2~s2-007".
  std::string name;                ///< ObjectSpec::ProcessName of the steps: "G-PW-P".
  std::vector<ProcessStep> steps;  ///< ParseProcessFolderName(folder_name).
  int32_t process = -1;            ///< Index in ObjectSpec::processes, -1 when not listed.
};

/// One object folder.
struct ObjectEntry {
  ObjectSpec spec;     ///< object.json, calibrations checked against calibration.json.
  std::string folder;  ///< ROOT/<object>.
  std::string configuration_folder;        ///< ROOT/<object>/configuration (may not exist yet).
  std::vector<OperationEntry> operations;  ///< In spec.operations order.
  std::vector<ProcessEntry> processes;     ///< Sorted by folder name.

  /// @throws InvalidArgument naming the codes if `code` is unknown.
  const OperationEntry& operation(std::string_view code) const;
};

/// An opened information system (nothing but the folder scan and the small
/// JSON files is read; recordings are read with ReadRecording).
struct InformationSystem {
  std::string root;
  Workbench workbench;
  primitives::PrimitiveConfig config;  ///< primitives.json.
  std::optional<io::Json> generator;   ///< information-system.json's "generator", if any.
  std::vector<ObjectEntry> objects;    ///< In information-system.json order.
  /// PrimitiveFileVocabulary of every RecordingVariables(config.streams) name.
  std::map<std::string, LabelVocabulary> vocabularies;

  /// @throws InvalidArgument naming the objects if `name` is unknown.
  const ObjectEntry& object(std::string_view name) const;
  /// The workbench and every object's specification.
  Catalogue catalogue() const;
  /// ReadRecordingFolder(entry.folder, variables, config).
  PrimitiveRecording ReadRecording(const RecordingEntry& entry,
                                   std::span<const std::string> variables) const;
};

/// Scans and validates the tree at `root`. Every problem is collected before
/// throwing: a missing or unreadable JSON file, an unknown format or a newer
/// version, a folder information-system.json or object.json does not list (or
/// a listed one missing), a name in object.json differing from its folder,
/// calibration.json disagreeing with object.json, a process folder name that
/// does not parse or names unknown operations or areas, a recording folder
/// missing a primitive file, hand.csv or recording.json. Hidden entries
/// ("....") and unknown plain files are ignored.
/// A recording folder needs the primitive files of RecordingVariables(
/// primitives.json's streams) and hand.csv only with the position sensor.
/// Then warns through `reporter` (null-safe) once per sensor group absent
/// from primitives.json (primitives::ReportAbsentSensors).
/// @throws InputError with one diagnostic per problem, each naming the path.
InformationSystem OpenInformationSystem(const std::string& root, Reporter* reporter = nullptr);

/// One recording for InformationSystemWriter::Add.
struct WriterRecording {
  const Demonstration* raw = nullptr;  ///< Not owned; must outlive the Add call.
  /// Timed ground truth. Empty for an operation demonstration: one segment
  /// over the whole recording, location "".
  std::vector<TruthSegment> truth;
  std::string operation;           ///< An operation demonstration: its code. "" for a process.
  std::vector<ProcessStep> steps;  ///< A process: its folder name's steps.
  std::string suffix;              ///< A process: its folder name's suffix.
};

/// Writes a new information system (used by `pbd generate`). Everything goes
/// to `ROOT.partial/` (one io::FolderTransaction); Commit() writes dataset.json and
/// information-system.json and renames the folder to ROOT, so no
/// half-written tree is ever visible under ROOT. A writer destroyed without
/// Commit() removes `ROOT.partial/`.
/// @code
///   auto w = InformationSystemWriter::Create("out", catalogue, config, {{"seed", 7}});
///   w.AddOperationDemonstration("bottle_big", "G", demo);
///   w.AddProcess("bottle_big", steps, "s1-000", demo2, truth2);
///   w.Commit();
/// @endcode
class InformationSystemWriter {
 public:
  /// Creates ROOT.partial/ with workbench.json, primitives.json and every
  /// object's object.json, configuration/, operation folders (calibration.json,
  /// models/, demonstrations/) and processes/. A leftover ROOT.partial/ of an
  /// interrupted writer (it holds the marker file `.apprentice-partial`) is
  /// removed first. `generator` is null (absent) or an object recorded in
  /// information-system.json.
  /// @throws InvalidArgument when ROOT exists and is not an empty folder, when
  ///   ROOT.partial exists and is not a leftover, for an invalid catalogue or
  ///   config or a generator that is not an object; IoError when a write fails.
  static InformationSystemWriter Create(const std::string& root, const Catalogue& catalogue,
                                        const primitives::PrimitiveConfig& config,
                                        io::Json generator = nullptr);

  InformationSystemWriter(InformationSystemWriter&& other) noexcept;
  InformationSystemWriter& operator=(InformationSystemWriter&&) = delete;
  InformationSystemWriter(const InformationSystemWriter&) = delete;
  InformationSystemWriter& operator=(const InformationSystemWriter&) = delete;
  ~InformationSystemWriter();

  /// Writes the recordings of `object`: first every one is checked (known
  /// operation codes and areas, a valid suffix, an id unique in the writer and
  /// a plain file name, a folder not yet used, the same streams and channels
  /// as the first recording written), then the primitives are extracted in
  /// parallel (OpenMP; the output does not depend on the thread count) and
  /// the folders written in order. When anything fails, the folders this call
  /// wrote are removed and the writer is as before.
  /// @throws InvalidArgument, InputError (as ExtractPrimitives), IoError.
  void Add(const std::string& object, std::span<const WriterRecording> recordings);
  /// Add of one operation demonstration, in ROOT/<object>/<operation>/demonstrations/<raw.id>/.
  void AddOperationDemonstration(const std::string& object, const std::string& operation,
                                 const Demonstration& raw,
                                 const std::vector<TruthSegment>& truth = {});
  /// Add of one process, in ROOT/<object>/processes/<ProcessFolderName(steps, suffix)>/.
  void AddProcess(const std::string& object, std::span<const ProcessStep> steps,
                  std::string_view suffix, const Demonstration& raw,
                  const std::vector<TruthSegment>& truth);

  /// Recordings written so far.
  int64_t size() const { return static_cast<int64_t>(entries_.size()); }
  const std::string& root() const { return root_; }

  /// Writes dataset.json (when at least one recording was added) and
  /// information-system.json, flushes the tree to disk (syncfs) and renames
  /// ROOT.partial to ROOT. The writer is finished afterwards.
  /// @throws IoError when ROOT appeared meanwhile and is not empty, or a write fails.
  void Commit();

 private:
  InformationSystemWriter() = default;
  std::string root_;
  /// ROOT.partial/ until Commit (io/folder_transaction.h); empty afterwards.
  std::optional<io::FolderTransaction> folder_;
  Catalogue catalogue_;
  primitives::PrimitiveConfig config_;
  io::Json generator_;
  LabelVocabulary operation_vocabulary_;   ///< The "operation" level of dataset.json.
  std::vector<StreamDefinition> streams_;  ///< From the first recording.
  std::vector<io::DemonstrationEntry> entries_;
  std::set<std::string> folders_;  ///< Recording folders written, relative to ROOT.
  std::set<std::string> ids_;      ///< Demonstration ids written.
};

}  // namespace apprentice::pbd
