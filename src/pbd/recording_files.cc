// SPDX-License-Identifier: Apache-2.0
// The files of one recording folder of an information system
// (docs/formats.md section 11): primitive files, hand.csv, truth.json and
// recording.json, their readers and writers, and the helpers the reader and
// the writer of the whole tree share (information_system_files.h).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/edit_distance.h"
#include "apprentice/core/error.h"
#include "apprentice/io/csv.h"
#include "apprentice/io/file.h"
#include "apprentice/io/text.h"
#include "apprentice/pbd/information_system.h"
#include "apprentice/primitives/streams.h"
#include "information_system_files.h"

namespace apprentice::pbd {

namespace fs = std::filesystem;

namespace internal {
namespace {

bool IsAlnum(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
}

}  // namespace

std::string JoinQuoted(const std::vector<std::string>& names) {
  if (names.empty()) return "(none)";
  std::string out;
  for (const auto& n : names) out += fmt::format("{}\"{}\"", out.empty() ? "" : ", ", n);
  return out;
}

bool IsToken(std::string_view s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(), [](char c) { return IsAlnum(c) || c == '_'; });
}

bool IsFileName(std::string_view s) {
  if (s.empty() || (!IsAlnum(s.front()) && s.front() != '_')) return false;
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return IsAlnum(c) || c == '_' || c == '-' || c == '.'; });
}

std::string PathIn(const std::string& dir, std::string_view name) {
  return (fs::path(dir) / fs::path(std::string(name))).string();
}

bool IsRegularFile(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

void MakeFolder(const std::string& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) throw IoError(fmt::format("{}: cannot create the folder: {}", path, ec.message()));
}

void CheckTruth(std::span<const TruthSegment> truth) {
  for (size_t i = 0; i < truth.size(); ++i) {
    const TruthSegment& s = truth[i];
    if (!IsToken(s.operation)) {
      throw InvalidArgument(fmt::format(
          "truth segment {}: expected an operation code of letters, digits and '_', found {}", i,
          QuoteFound(s.operation)));
    }
    if (!s.location.empty() && !IsToken(s.location)) {
      throw InvalidArgument(fmt::format(
          "truth segment {}: expected an area name of letters, digits and '_' (or \"\"), found {}",
          i, QuoteFound(s.location)));
    }
    if (!(std::isfinite(s.start_s) && std::isfinite(s.end_s) && s.end_s >= s.start_s)) {
      throw InvalidArgument(
          fmt::format("truth segment {}: expected finite times with end ≥ start, found [{}, {}]", i,
                      s.start_s, s.end_s));
    }
    if (i > 0 && s.start_s < truth[i - 1].start_s) {
      throw InvalidArgument(
          fmt::format("truth segment {}: starts at {}, expected a start ≥ the previous one ({})", i,
                      s.start_s, truth[i - 1].start_s));
    }
  }
}

void CheckStreamNames(const Demonstration& raw) {
  if (raw.streams.empty()) {
    throw InvalidArgument(fmt::format("demonstration {}: expected at least one stream, found none",
                                      QuoteFound(raw.id)));
  }
  const auto& variables = RecordingVariables();
  for (const auto& [name, series] : raw.streams) {
    const bool reserved = name == "hand" || name == "truth" || name == "recording" ||
                          std::find(variables.begin(), variables.end(), name) != variables.end();
    if (!IsFileName(name) || reserved) {
      throw InvalidArgument(fmt::format(
          "demonstration {}: stream {}: expected a plain file name (letters, digits, '_', '-', "
          "'.') other than \"hand\", \"truth\", \"recording\" and the primitive variables",
          QuoteFound(raw.id), QuoteFound(name)));
    }
  }
}

ExtractedRecording ExtractRecording(const Demonstration& raw,
                                    const primitives::PrimitiveConfig& config) {
  ExtractedRecording out;
  out.streams = primitives::ExtractPrimitives(raw, config.thresholds, config.streams);
  const primitives::SampledHand hand = primitives::SampleHand(raw, config.streams);
  // ToRecording is the one definition of the recogniser's view; the files
  // are written from it so that ReadRecordingFolder gives it back exactly.
  out.recording = ToRecording(raw.id, raw.subject, out.streams, hand);
  return out;
}

std::vector<FileContent> RecordingFolderFiles(const Demonstration& raw,
                                              std::span<const TruthSegment> truth,
                                              std::map<std::string, std::string> metadata,
                                              const primitives::PrimitiveConfig& config) {
  std::vector<FileContent> files;
  for (const auto& [name, series] : raw.streams) {
    files.push_back({name + ".csv", io::FormatTimeSeriesCsv(series)});
  }
  std::vector<FileContent> derived = DerivedRecordingFiles(raw, truth, std::move(metadata), config);
  files.insert(files.end(), std::make_move_iterator(derived.begin()),
               std::make_move_iterator(derived.end()));
  return files;
}

std::vector<FileContent> DerivedRecordingFiles(const Demonstration& raw,
                                               std::span<const TruthSegment> truth,
                                               std::map<std::string, std::string> metadata,
                                               const primitives::PrimitiveConfig& config) {
  std::vector<FileContent> files;
  const ExtractedRecording extracted = ExtractRecording(raw, config);
  const PrimitiveRecording& recording = extracted.recording;
  for (const auto& s : extracted.streams.streams) {
    files.push_back(
        {s.name + ".csv", FormatPrimitiveFile(recording.variable(s.name), s.vocabulary)});
  }
  // Without a position sensor there are no hand coordinates (and no
  // locations): no hand.csv rather than made-up positions.
  if (config.streams.sensors.position) {
    files.push_back(
        {std::string(kHandFile), FormatHandFile(recording.hand_times, recording.hand_positions)});
  }
  files.push_back(
      {std::string(kRecordingFile), FormatRecordingInfo({.id = raw.id,
                                                         .subject = raw.subject,
                                                         .start_s = recording.start_s,
                                                         .end_s = recording.end_s,
                                                         .metadata = std::move(metadata)})});
  files.push_back({std::string(kTruthFile), FormatTruthFile(truth)});
  return files;
}

PrimitiveRecording ReadRecordingWith(const std::string& dir, std::span<const std::string> variables,
                                     const std::map<std::string, LabelVocabulary>& vocabularies,
                                     const primitives::StreamOptions& streams) {
  std::vector<const LabelVocabulary*> vocab;
  std::vector<LabelVocabulary> built;
  built.reserve(variables.size());
  for (const auto& v : variables) {
    if (auto it = vocabularies.find(v); it != vocabularies.end()) {
      vocab.push_back(&it->second);
    } else {
      built.push_back(PrimitiveFileVocabulary(v, streams));
      vocab.push_back(&built.back());
    }
  }
  PrimitiveRecording recording;
  Problems problems;
  RecordingInfo info;
  problems.Try([&] { info = ReadRecordingInfo(PathIn(dir, kRecordingFile)); });
  for (size_t i = 0; i < variables.size(); ++i) {
    problems.Try([&] {
      recording.variables[variables[i]] =
          ReadPrimitiveFile(PathIn(dir, variables[i] + ".csv"), *vocab[i]);
    });
  }
  HandTrack hand;
  if (streams.sensors.position) problems.Try([&] { hand = ReadHandFile(PathIn(dir, kHandFile)); });
  problems.ThrowIfAny();
  recording.id = std::move(info.id);
  recording.subject = std::move(info.subject);
  recording.start_s = info.start_s;
  recording.end_s = info.end_s;
  if (auto v = info.metadata.find("variant"); v != info.metadata.end())
    recording.variant = v->second;
  recording.hand_times = std::move(hand.times);
  recording.hand_positions = std::move(hand.positions);
  return recording;
}

}  // namespace internal

using namespace internal;

namespace {

constexpr std::string_view kPrimitiveHeader = "time,symbol";
constexpr std::string_view kHandHeader = "time,x,y,z";

std::string ClosestNames(std::string_view found, const LabelVocabulary& vocabulary) {
  constexpr size_t kShown = 3;
  // Names are short (<= 40 characters); a longer found text cannot be close,
  // and cutting it bounds the work on hostile input.
  found = found.substr(0, 64);
  std::vector<std::pair<size_t, int32_t>> d;
  for (int32_t i = 0; i < vocabulary.size(); ++i) {
    d.emplace_back(static_cast<size_t>(Levenshtein(found, vocabulary.Name(i))), i);
  }
  std::stable_sort(d.begin(), d.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::string> names;
  for (size_t k = 0; k < std::min(kShown, d.size()); ++k) {
    names.push_back(vocabulary.Name(d[k].second));
  }
  return JoinQuoted(names);
}

// A symbol name that one plain CSV field reads back unchanged.
bool IsPlainField(std::string_view name) {
  if (name.empty() || io::IsBlank(name.front()) || io::IsBlank(name.back())) return false;
  return name.find_first_of(",\"\r\n") == std::string_view::npos;
}

}  // namespace

// ---------------------------------------------------------------------------
// Files of a recording folder

const std::vector<std::string>& RecordingVariables() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v = primitives::VariableNames();
    v.emplace_back(primitives::kDemoLong);
    return v;
  }();
  return names;
}

std::vector<std::string> RecordingVariables(const primitives::StreamOptions& streams) {
  std::vector<std::string> v = primitives::ExtractedVariables(streams);
  v.emplace_back(primitives::kDemoLong);
  return v;
}

LabelVocabulary PrimitiveFileVocabulary(std::string_view variable,
                                        const primitives::StreamOptions& streams) {
  if (variable == primitives::kDemoLong) {
    return primitives::DemoLongVocabulary(primitives::MergedVariables(streams));
  }
  return primitives::VariableVocabulary(variable);
}

std::string FormatPrimitiveFile(const SymbolSequence& sequence, const LabelVocabulary& vocabulary) {
  if (sequence.symbols.size() != sequence.times.size()) {
    throw InvalidArgument(fmt::format("primitive sequence: {} symbols but {} times, expected equal",
                                      sequence.symbols.size(), sequence.times.size()));
  }
  std::string out(kPrimitiveHeader);
  out += '\n';
  for (size_t i = 0; i < sequence.size(); ++i) {
    const double t = sequence.times[i];
    if (!std::isfinite(t) || (i > 0 && t < sequence.times[i - 1])) {
      throw InvalidArgument(fmt::format(
          "primitive sequence: time {} at position {}, expected finite non-decreasing times", t,
          i));
    }
    const int32_t id = sequence.symbols[i];
    if (id < 0 || id >= vocabulary.size()) {
      throw InvalidArgument(
          fmt::format("primitive sequence: symbol id {} at position {}, expected an id in [0, {})",
                      id, i, vocabulary.size()));
    }
    const std::string& name = vocabulary.Name(id);
    if (!IsPlainField(name)) {
      throw InvalidArgument(fmt::format(
          "primitive sequence: symbol name {} would not read back as one CSV field, expected no "
          "',', '\"', line break or blanks at its ends",
          QuoteFound(name)));
    }
    // fmt's `{}` prints the shortest text that reads back as the same double.
    fmt::format_to(std::back_inserter(out), "{},{}\n", t, name);
  }
  return out;
}

SymbolSequence ParsePrimitiveFile(std::string_view text, const std::string& file,
                                  const LabelVocabulary& vocabulary) {
  io::CsvRowReader lines(text, file, kPrimitiveHeader);
  SymbolSequence s;
  while (lines.Next()) {
    const auto& fields = lines.fields();
    const double t = lines.Number(fields[0], "a time in seconds");
    if (!s.times.empty() && t < s.times.back()) {
      lines.Fail(fields[0].column,
                 fmt::format("expected a time ≥ {} (times are non-decreasing), found {}",
                             s.times.back(), QuoteFound(fields[0].text)));
    }
    const std::string& name = fields[1].text;
    if (name.empty()) lines.Fail(fields[1].column, "expected a symbol name, found an empty field");
    const auto id = vocabulary.Find(name);
    if (!id) {
      lines.Fail(fields[1].column,
                 fmt::format("expected a symbol of the variable's vocabulary ({} symbols; the "
                             "closest: {}), found {}",
                             vocabulary.size(), ClosestNames(name, vocabulary), QuoteFound(name)));
    }
    s.times.push_back(t);
    s.symbols.push_back(*id);
  }
  return s;
}

SymbolSequence ReadPrimitiveFile(const std::string& path, const LabelVocabulary& vocabulary) {
  return ParsePrimitiveFile(io::ReadInputFile(path), path, vocabulary);
}

std::string FormatHandFile(std::span<const double> times,
                           std::span<const Eigen::Vector3d> positions) {
  if (times.size() != positions.size()) {
    throw InvalidArgument(fmt::format("hand track: {} times but {} positions, expected equal",
                                      times.size(), positions.size()));
  }
  std::string out(kHandHeader);
  out += '\n';
  for (size_t i = 0; i < times.size(); ++i) {
    const Eigen::Vector3d& p = positions[i];
    if (!std::isfinite(times[i]) || !p.allFinite() || (i > 0 && !(times[i] > times[i - 1]))) {
      throw InvalidArgument(fmt::format(
          "hand track: step {} (time {}), expected finite values and strictly increasing times", i,
          times[i]));
    }
    fmt::format_to(std::back_inserter(out), "{},{},{},{}\n", times[i], p.x(), p.y(), p.z());
  }
  return out;
}

HandTrack ParseHandFile(std::string_view text, const std::string& file) {
  io::CsvRowReader lines(text, file, kHandHeader);
  HandTrack hand;
  while (lines.Next()) {
    const auto& fields = lines.fields();
    const double t = lines.Number(fields[0], "a time in seconds");
    if (!hand.times.empty() && !(t > hand.times.back())) {
      lines.Fail(fields[0].column,
                 fmt::format("expected a time after {} (strictly increasing), found {}",
                             hand.times.back(), QuoteFound(fields[0].text)));
    }
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
      p(k) = lines.Number(fields[static_cast<size_t>(k) + 1], "a coordinate in metres");
    }
    hand.times.push_back(t);
    hand.positions.push_back(p);
  }
  return hand;
}

HandTrack ReadHandFile(const std::string& path) {
  return ParseHandFile(io::ReadInputFile(path), path);
}

std::string FormatTruthFile(std::span<const TruthSegment> truth) {
  CheckTruth(truth);
  io::Json j;
  j["format"] = kTruthFormat;
  j["version"] = kTruthVersion;
  io::Json segments = io::Json::array();
  for (const auto& s : truth) {
    io::Json o;
    o["operation"] = s.operation;
    o["location"] = s.location;
    o["start_s"] = io::FiniteNumber(s.start_s, "start_s");
    o["end_s"] = io::FiniteNumber(s.end_s, "end_s");
    segments.push_back(std::move(o));
  }
  j["segments"] = std::move(segments);
  return io::DumpJson(j);
}

std::vector<TruthSegment> ParseTruthFile(std::string_view text, const std::string& file) {
  const io::JsonDocument doc = io::ParseJson(text, file);
  const io::JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected a JSON object (a recording's ground truth)");
  root.CheckKeys({"format", "version", "segments"});
  io::CheckFormatHeader(root, kTruthFormat, kTruthVersion, "truth");
  const io::JsonValue segments = root.At("segments");
  const size_t n = segments.ArraySize();
  std::vector<TruthSegment> truth;
  for (size_t i = 0; i < n; ++i) {
    const io::JsonValue o = segments.At(i);
    if (!o.is_object())
      o.Fail("expected a segment {\"operation\", \"location\", \"start_s\", \"end_s\"}");
    o.CheckKeys({"operation", "location", "start_s", "end_s"});
    TruthSegment s;
    s.operation = o.At("operation").String();
    if (!IsToken(s.operation)) {
      o.At("operation")
          .Fail(fmt::format("expected an operation code of letters, digits and '_', found {}",
                            QuoteFound(s.operation)));
    }
    s.location = o.At("location").String();
    if (!s.location.empty() && !IsToken(s.location)) {
      o.At("location")
          .Fail(fmt::format("expected an area name of letters, digits and '_' (or \"\"), found {}",
                            QuoteFound(s.location)));
    }
    s.start_s = o.At("start_s").Number();
    if (!truth.empty() && s.start_s < truth.back().start_s) {
      o.At("start_s").Fail(fmt::format("expected a start ≥ the previous segment's ({}), found {}",
                                       truth.back().start_s, s.start_s));
    }
    s.end_s = o.At("end_s").Number();
    if (s.end_s < s.start_s) {
      o.At("end_s").Fail(
          fmt::format("expected an end ≥ the start {}, found {}", s.start_s, s.end_s));
    }
    truth.push_back(std::move(s));
  }
  return truth;
}

std::vector<TruthSegment> ReadTruthFile(const std::string& path) {
  return ParseTruthFile(io::ReadInputFile(path, io::JsonReadLimits()), path);
}

std::string FormatRecordingInfo(const RecordingInfo& info) {
  if (info.id.empty()) throw InvalidArgument("recording info: expected a non-empty id, found \"\"");
  if (!(std::isfinite(info.start_s) && std::isfinite(info.end_s) && info.end_s >= info.start_s)) {
    throw InvalidArgument(
        fmt::format("recording info {}: expected finite times with end_s ≥ start_s, found [{}, {}]",
                    QuoteFound(info.id), info.start_s, info.end_s));
  }
  io::Json j;
  j["format"] = kRecordingFormat;
  j["version"] = kRecordingVersion;
  j["id"] = info.id;
  j["subject"] = info.subject;
  j["start_s"] = info.start_s;
  j["end_s"] = info.end_s;
  io::Json metadata = io::Json::object();
  for (const auto& [k, v] : info.metadata) metadata[k] = v;
  j["metadata"] = std::move(metadata);
  return io::DumpJson(j);
}

RecordingInfo ParseRecordingInfo(std::string_view text, const std::string& file) {
  const io::JsonDocument doc = io::ParseJson(text, file);
  const io::JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected a JSON object (a recording's description)");
  root.CheckKeys({"format", "version", "id", "subject", "start_s", "end_s", "metadata"});
  io::CheckFormatHeader(root, kRecordingFormat, kRecordingVersion, "recording");
  RecordingInfo info;
  info.id = root.At("id").Name();
  info.subject = root.At("subject").String();
  info.start_s = root.At("start_s").Number();
  info.end_s = root.At("end_s").Number();
  if (info.end_s < info.start_s) {
    root.At("end_s").Fail(
        fmt::format("expected an end ≥ start_s {}, found {}", info.start_s, info.end_s));
  }
  const io::JsonValue metadata = root.At("metadata");
  for (const auto& key : metadata.Keys()) info.metadata[key] = metadata.At(key).String();
  return info;
}

RecordingInfo ReadRecordingInfo(const std::string& path) {
  return ParseRecordingInfo(io::ReadInputFile(path, io::JsonReadLimits()), path);
}

void WriteRecordingFolder(const std::string& dir, const Demonstration& raw,
                          const std::vector<TruthSegment>& truth,
                          const primitives::PrimitiveConfig& config) {
  if (raw.id.empty()) throw InvalidArgument("demonstration: expected a non-empty id, found \"\"");
  CheckStreamNames(raw);
  CheckTruth(truth);
  const auto files = RecordingFolderFiles(raw, truth, raw.metadata, config);
  MakeFolder(dir);
  for (const auto& f : files) io::WriteFileAtomically(PathIn(dir, f.name), f.text);
}

PrimitiveRecording ReadRecordingFolder(const std::string& dir,
                                       std::span<const std::string> variables,
                                       const primitives::PrimitiveConfig& config) {
  return ReadRecordingWith(dir, variables, {}, config.streams);
}

}  // namespace apprentice::pbd
