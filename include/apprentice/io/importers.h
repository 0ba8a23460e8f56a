// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Importers of public datasets into the apprentice data model: JIGSAWS
/// (kinematics + gesture transcriptions + meta file), UEA/UCR `.ts` files and
/// UCI Libras Movement, ICSC-HMM MAT files. Each builds a `Dataset` in memory; `SaveDatasetFolder`
/// (io/dataset_io.h) writes it as a dataset folder (docs/formats.md section 1) atomically.
///
/// Every reader is strict: a malformed input throws InputError at
/// file:line:column with what was expected and what was found. The `Parse*`
/// functions work on text so that tests and fuzzers can drive them directly.

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/dataset.h"
#include "apprentice/core/reporter.h"
#include "apprentice/core/time_series.h"

namespace apprentice::io {

// ---------------------------------------------------------------------------
// JIGSAWS

/// The JIGSAWS frame rate: the release has no time column, its readme states 30 Hz.
inline constexpr double kJigsawsRateHz = 30.0;
/// Kinematic variables per frame (4 manipulators x 19).
inline constexpr int kJigsawsChannels = 76;

/// The 76 JIGSAWS channels, lowercase `<block>_<field>` (`master_left_pos_x`,
/// ..., `slave_right_gripper_angle`), with units m, 1 (rotation matrix), m/s,
/// rad/s and rad, in the release's column order.
std::vector<Channel> JigsawsChannels();

/// The release's spelling of a task (`Knot_Tying`, `Needle_Passing`,
/// `Suturing`) from any case, with or without underscores (`knot_tying`,
/// `KNOTTYING`). @throws InvalidArgument naming the three tasks otherwise.
std::string JigsawsTaskName(std::string_view task);

/// The `--task` value that imports every task present (any case).
inline constexpr std::string_view kJigsawsAllTasks = "all";
/// The dataset name of an import of every task.
inline constexpr std::string_view kJigsawsAllDatasetName = "jigsaws-all";
/// The label level that holds each trial's task (every task import only).
inline constexpr const char* kJigsawsTaskLevel = "task";

/// The tasks present under `root`, in the release's order (`Knot_Tying`,
/// `Needle_Passing`, `Suturing`): a task is present when one of
/// `kinematics/<task>/`, `transcriptions/<task>/` (the shared copy) or
/// `<Task>/` (the original release) is a folder; when none is, `root` itself
/// is the one task if it is named after a task and has
/// `kinematics/AllGestures/`. Present does not mean valid: ImportJigsaws
/// checks the files.
std::vector<std::string> JigsawsTasksPresent(const std::string& root);

/// How a kinematics file is written.
enum class JigsawsKinematicsFormat {
  kCsv,         ///< A header row of 76 names, then comma-separated rows (the shared copy).
  kWhitespace,  ///< No header, 76 blank-separated numbers per row (the original release).
};

/// Parses one kinematics file: row i (1-based) is frame i - 1, 76 finite
/// numbers per row, at 30 Hz. @throws InputError at file:line:column for a
/// wrong header name, a ragged row, a bad or non-finite number, an empty
/// line before the last row, or no rows.
TimeSeries ParseJigsawsKinematics(std::string_view text, const std::string& file,
                                  JigsawsKinematicsFormat format);

/// One line of a transcription: frames `first`..`last`, 1-based inclusive.
struct JigsawsSegment {
  int64_t first = 0;
  int64_t last = 0;
  int32_t gesture = 0;  ///< k of `Gk`.
};

/// Parses a transcription (`start end Gk` per line, blank-separated; blank
/// lines ignored) against a trial of `num_frames` frames.
/// @throws InputError at file:line:column unless 1 <= start <= end <=
///   num_frames, segments are in order without overlap, and the label is
///   `G` followed by a positive integer without leading zeros.
std::vector<JigsawsSegment> ParseJigsawsTranscription(std::string_view text,
                                                      const std::string& file, int64_t num_frames);

/// One trial's row of a meta file.
struct JigsawsMeta {
  std::string skill_level;  ///< "N", "I" or "E".
  int32_t grs = 0;          ///< Global rating score (total).
  /// Respect for tissue, suture/needle handling, time and motion, flow of
  /// operation, overall performance, quality of final product (JIGSAWS readme order).
  std::vector<int32_t> grs_items;
};

/// The metadata keys of the six GRS items, in meta-file column order.
const std::vector<std::string>& JigsawsGrsKeys();

/// Parses a meta file: per line a trial id, the skill level (N/I/E), the GRS
/// total and its 6 items, blank-separated (the release uses tabs, some of
/// them doubled). @throws InputError at file:line:column for another field
/// count, an unknown skill level, a non-integer score or a repeated trial.
std::map<std::string, JigsawsMeta> ParseJigsawsMeta(std::string_view text, const std::string& file);

/// Options of ImportJigsaws.
struct JigsawsImportOptions {
  /// Any spelling JigsawsTaskName accepts, or `all` (kJigsawsAllTasks):
  /// every task present (JigsawsTasksPresent).
  std::string task = "knot_tying";
  /// Keep trials without a transcription, all frames unlabelled.
  bool include_unlabelled = false;
  bool require_meta = true;  ///< False: a missing meta file or row is no error.
  Reporter* reporter = nullptr;
  /// When set, receives the ids of trials skipped for lack of a transcription.
  std::vector<std::string>* skipped = nullptr;
  /// When set, receives the ids of transcriptions skipped for lack of a
  /// kinematics file (both kinds of skip are logged as warnings naming them).
  std::vector<std::string>* skipped_without_kinematics = nullptr;
};

/// Imports one task of a JIGSAWS tree at `root`, in either layout (found
/// automatically):
/// - the shared copy: `kinematics/<task>/<Task>_<S><NNN>.csv[.gz]`,
///   `transcriptions/<task>/<Task>_<S><NNN>.txt`, `meta/meta_file_<Task>.txt`;
/// - the original release: `<Task>/kinematics/AllGestures/<Task>_<S><NNN>.txt`,
///   `<Task>/transcriptions/...`, `<Task>/meta_file_<Task>.txt` (`root` may
///   also be the `<Task>` folder itself).
///
/// The dataset is `jigsaws-<task>`: one demonstration per trial (id
/// `<Task>_<S><NNN>`, subject `S`, trial NNN), stream `kinematics` (76
/// channels, 30 Hz), label level `gesture` (vocabulary = the gestures of the
/// task's transcriptions by gesture number), metadata `task`, `skill_level`,
/// `grs` and the six `grs_*` items. Trials load in parallel; the result does
/// not depend on the thread count.
///
/// With `task` = `all`, every task present is imported into one dataset
/// `jigsaws-all`, tasks in the release's order, each task's trials in their
/// order, each task in its own layout. Ids keep the task prefix, so they are
/// unique across tasks. Level `gesture` has one vocabulary over all tasks (the
/// union of the gestures read, by number: G1 is one label in every task);
/// level `task` (kJigsawsTaskLevel) labels every frame of a trial with its
/// task (vocabulary: the tasks of the imported trials). Absent tasks are
/// skipped; the options apply to every task.
/// @throws InputError naming every bad file (in trial order), for a folder
///   in neither layout, a file name that is not `<Task>_<S><NNN>`, or a trial
///   missing from the meta file; under `all`, for a task with a folder but
///   no kinematics folder (naming that folder) and for no task present
///   (naming what was looked for).
/// @throws InvalidArgument for an unknown task.
Dataset ImportJigsaws(const std::string& root, const JigsawsImportOptions& options = {});

// ---------------------------------------------------------------------------
// UEA/UCR .ts

/// One case (series) of a `.ts` file: T frames x D channels (NaN = `?`).
struct TsCase {
  FrameMatrix values;
  std::string label;  ///< One of TsFile::class_labels.
  int64_t line = 0;   ///< Where the case is, for messages.
};

/// A parsed `.ts` file.
struct TsFile {
  std::string problem_name;
  bool missing = false;
  int64_t dimensions = 0;
  bool equal_length = false;
  std::optional<int64_t> series_length;
  std::vector<std::string> class_labels;  ///< As declared by `@classLabel true ...`.
  std::vector<TsCase> cases;
};

/// Parses sktime `.ts` text: `#` comment lines, then the header tags in the
/// order `@problemName`, `@timeStamps`, `@missing`, `@univariate`,
/// `@dimensions`, `@equalLength`, `@seriesLength`, `@classLabel`, `@data`
/// (tags case-insensitive; `@missing`, `@dimensions`, `@equalLength` and
/// `@seriesLength` optional), then one case per line: D `:`-separated
/// channels of `,`-separated values, then `:` and the class label.
/// @throws InputError at file:line:column for a tag out of order, repeated,
///   unknown or missing, `@timeStamps true` or `@classLabel false` (not
///   supported), a bad value, a case with another channel count, channels of
///   different lengths, a length other than the declared one, `?` under
///   `@missing false`, or an undeclared class label.
TsFile ParseTs(std::string_view text, const std::string& file);

/// Options of ImportTs.
struct TsImportOptions {
  double rate_hz = 1.0;  ///< The archive stores no rate.
  Reporter* reporter = nullptr;
};

/// The split of a `.ts` file from its name: `train` for `..._TRAIN.ts`, `test`
/// for `..._TEST.ts` (any case, `.gz` allowed), else the file stem.
std::string TsSplitName(const std::string& path);

/// Imports `.ts` files of one problem into one dataset named after it: per
/// case a demonstration `<problem>_<split>_<NNNN>` (1-based within its file)
/// with metadata `split` and `class`, stream `series` with channels
/// `dim_0...dim_{D-1}` at `rate_hz`.
/// @throws InputError for a bad file, or files that disagree on the problem
///   name, the dimensions or the class labels, or share a split.
/// @throws InvalidArgument for no files or a rate that is not positive.
Dataset ImportTs(std::span<const std::string> files, const TsImportOptions& options = {});

// ---------------------------------------------------------------------------
// UCI Libras Movement

/// The 15 Libras class names, index = class - 1 (movement_libras.names section 7).
const std::vector<std::string>& LibrasClassNames();

/// Parses `movement_libras*.data` text (LF or CRLF; blank lines ignored): per
/// row 90 coordinates x1,y1,...,x45,y45 and the class 1-15. The dataset is
/// `libras`: per row a demonstration `libras_<NNN>` (row number) with
/// metadata `class` ("1"..."15") and `class_name`, stream `trajectory`
/// (channels x, y; 45 frames at 1 Hz).
/// @throws InputError at file:line:column for another field count, a bad or
///   non-finite coordinate, or a class outside 1-15.
Dataset ParseLibras(std::string_view text, const std::string& file);

/// Reads `path` (plain or gzip) with ParseLibras.
Dataset ImportLibras(const std::string& path);

// ---------------------------------------------------------------------------
// ICSC-HMM kinesthetic demonstrations (MAT v5, read with libmatio)

/// The recordings of nbfigueroa/ICSC-HMM `test-data/` (docs/formats.md section 12.4).
enum class IcscKind {
  kAuto,     ///< Recognised by the variable names.
  kWiping,   ///< `proc_data{i}` structs {name, dt, X 13xT, X_dot 6xT, H, J 7xT}, `True_states`.
  kGrating,  ///< `Data{i}` (T x 7 pose), `True_states{i}`.
  kPeeling,  ///< `Data_noObj{i}` (26 x T, two arms), `True_states_noObj{i}`.
};

/// `auto`, `wiping`, `grating`, `peeling` (any case). @throws InvalidArgument otherwise.
IcscKind ParseIcscKind(std::string_view kind);

/// The most numbers one file may hold, summed over every numeric array of the
/// variables read (2^24 = 16,777,216, 128 MiB as doubles): checked on the
/// dimensions before any data is read or inflated, so a compressed "MAT bomb"
/// is refused without the memory. The largest real file holds 0.6 million.
inline constexpr int64_t kIcscMaxElements = int64_t{1} << 24;
/// The most demonstrations (cells) one variable may hold.
inline constexpr int64_t kIcscMaxDemonstrations = 10000;
/// The rate of grating and peeling, whose files store no time: the LASA KUKA
/// set-up of the wiping recordings, whose `dt` is 0.0097-0.0121 s.
inline constexpr double kIcscDefaultRateHz = 100.0;

/// The wiping channels seed 004 learns from (its 12-D input, section III):
/// position, angular velocity, force, torque, in this order.
const std::vector<std::string>& IcscSeed004Channels();

/// Options of ImportIcsc.
struct IcscImportOptions {
  IcscKind kind = IcscKind::kAuto;
  /// Wiping only: write only IcscSeed004Channels() (12 channels).
  bool seed004_channels = false;
  /// Grating and peeling (wiping takes 1/dt of each demonstration).
  double rate_hz = kIcscDefaultRateHz;
};

/// Imports one ICSC-HMM MAT v5 file: dataset `icsc-<kind>`, one demonstration
/// `<kind>_<NN>` per cell (metadata source, kind, demonstration; wiping also
/// name), stream `robot`, label level `phase` (`phase1`..`phaseK`, K the largest
/// label) when the file has labels.
/// @throws InputError naming the file (and variable, row, column) for a file
///   that is not MAT v5 (v4, v7.3 HDF5 and others are refused), a missing
///   variable, a wrong class or shape (expected versus found), labels of
///   another length than the frames or not in 1..255, a NaN or infinite value,
///   dimensions past kIcscMaxElements or kIcscMaxDemonstrations, or a file
///   libmatio cannot read (its message; libmatio itself prints nothing).
/// @throws InvalidArgument for `seed004_channels` on another kind or a rate
///   that is not positive.
Dataset ImportIcsc(const std::string& path, const IcscImportOptions& options = {});

}  // namespace apprentice::io
