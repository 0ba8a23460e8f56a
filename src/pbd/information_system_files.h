// SPDX-License-Identifier: Apache-2.0
#pragma once

// The pieces the three files of the information system share (private to
// src/pbd): recording_files.cc (the files of one recording folder),
// information_system.cc (the reader) and information_system_writer.cc (the
// writer). Defined in recording_files.cc.

#include <map>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/pbd/information_system.h"

namespace apprentice::pbd::internal {

inline constexpr std::string_view kTruthFormat = "apprentice-pbd-truth";
inline constexpr std::string_view kRecordingFormat = "apprentice-pbd-recording";
inline constexpr std::string_view kCalibrationFormat = "apprentice-pbd-calibration";
inline constexpr int kTruthVersion = 1;
inline constexpr int kRecordingVersion = 1;
inline constexpr int kCalibrationVersion = 1;

inline constexpr std::string_view kHandFile = "hand.csv";
inline constexpr std::string_view kRecordingFile = "recording.json";
inline constexpr std::string_view kTruthFile = "truth.json";
inline constexpr std::string_view kLabelsFile = "operation.labels.csv";
inline constexpr std::string_view kCalibrationFile = "calibration.json";
inline constexpr std::string_view kObjectFile = "object.json";
inline constexpr std::string_view kWorkbenchFile = "workbench.json";
inline constexpr std::string_view kPrimitivesFile = "primitives.json";
inline constexpr std::string_view kOperationLevel = "operation";

/// "\"a\", \"b\"", or "(none)".
std::string JoinQuoted(const std::vector<std::string>& names);

/// Operation codes and area names as catalogue.cc accepts them.
bool IsToken(std::string_view s);

/// A name used as a file or folder name: letters, digits, '_', '-', '.', not
/// starting with '.' (hidden) or '-' (an option on a command line).
bool IsFileName(std::string_view s);

std::string PathIn(const std::string& dir, std::string_view name);

bool IsRegularFile(const std::string& path);

/// @throws IoError when the folder cannot be created.
void MakeFolder(const std::string& path);

/// @throws InvalidArgument for a bad truth segment (docs/formats.md section 11).
void CheckTruth(std::span<const TruthSegment> truth);

/// The stream file names of a demonstration, checked against the files of a
/// recording folder they could overwrite.
void CheckStreamNames(const Demonstration& raw);

/// The truth on `primary`'s frames (docs/formats.md section 11.10), each
/// segment labelled with the index of its truth segment; overlaps cut at the
/// previous end, segments covering no frame dropped (information_system_writer.cc).
std::vector<apprentice::Segment> TruthFrames(const TimeSeries& primary,
                                             std::span<const TruthSegment> truth);

struct FileContent {
  std::string name;  // within the recording folder
  std::string text;
};

/// primitives::ExtractPrimitives + SampleHand + ToRecording of one raw
/// demonstration: the recogniser's view (what the folder's files hold) and
/// the streams it came from (their vocabularies).
struct ExtractedRecording {
  primitives::PrimitiveStreams streams;
  PrimitiveRecording recording;
};
ExtractedRecording ExtractRecording(const Demonstration& raw,
                                    const primitives::PrimitiveConfig& config);

/// The files of a recording folder that the primitive configuration
/// decides: every primitive file, hand.csv, recording.json and truth.json.
std::vector<FileContent> DerivedRecordingFiles(const Demonstration& raw,
                                               std::span<const TruthSegment> truth,
                                               std::map<std::string, std::string> metadata,
                                               const primitives::PrimitiveConfig& config);

/// Every file of a recording folder but operation.labels.csv (seed 003
/// section 3.2.1: one file per primitive variable with the time of every primitive,
/// and the hand coordinates at every step).
std::vector<FileContent> RecordingFolderFiles(const Demonstration& raw,
                                              std::span<const TruthSegment> truth,
                                              std::map<std::string, std::string> metadata,
                                              const primitives::PrimitiveConfig& config);

/// Collects the problems of many files (style.md: readers that check many
/// files report every problem before throwing).
class Problems {
 public:
  void Add(const std::string& path, std::string message) {
    list_.push_back(Diagnostic{Location{.file = path}, std::move(message)});
  }
  // Runs `f`, keeping an InputError's diagnostics. True when it succeeded.
  template <class F>
  bool Try(F&& f) {
    try {
      f();
      return true;
    } catch (const InputError& e) {
      list_.insert(list_.end(), e.diagnostics().begin(), e.diagnostics().end());
      return false;
    }
  }
  bool empty() const { return list_.empty(); }
  void ThrowIfAny() {
    if (!list_.empty()) throw InputError(std::move(list_));
  }

 private:
  std::vector<Diagnostic> list_;
};

/// Reads the primitive files of `variables`, hand.csv and recording.json of
/// `dir`, reporting every bad file; `vocabularies` are used where given.
PrimitiveRecording ReadRecordingWith(const std::string& dir, std::span<const std::string> variables,
                                     const std::map<std::string, LabelVocabulary>& vocabularies,
                                     const primitives::StreamOptions& streams);

}  // namespace apprentice::pbd::internal
