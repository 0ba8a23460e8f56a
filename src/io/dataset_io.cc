// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/dataset_io.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>
#include <set>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/io/csv.h"
#include "apprentice/io/file.h"
#include "apprentice/io/folder_transaction.h"
#include "apprentice/io/paths.h"

namespace apprentice::io {
namespace fs = std::filesystem;

namespace {

std::string MetadataText(const JsonValue& v) {
  const Json& j = v.raw();
  if (j.is_string()) return j.get<std::string>();
  if (j.is_number() || j.is_boolean()) return j.dump();
  v.Fail("expected a string, number or boolean metadata value, found " +
         std::string(j.type_name()));
}

std::vector<Channel> ParseChannels(const JsonValue& v) {
  std::vector<Channel> channels;
  std::set<std::string> seen;
  const size_t n = v.ArraySize();
  if (n == 0) v.Fail("expected at least one channel, found an empty array");
  for (size_t i = 0; i < n; ++i) {
    JsonValue c = v.At(i);
    Channel ch;
    if (c.is_string()) {
      ch.name = c.Name();
    } else {
      c.CheckKeys({"name", "unit"});
      ch.name = c.At("name").Name();
      if (auto u = c.Find("unit")) ch.unit = u->String();
    }
    if (ch.name == "time")
      c.Fail("channel name \"time\" is reserved for the time column, expected another name");
    if (!seen.insert(ch.name).second)
      c.Fail(fmt::format("channel \"{}\" appears twice, expected unique names", ch.name));
    channels.push_back(std::move(ch));
  }
  return channels;
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ",") + n;
  return out;
}

}  // namespace

DatasetIndex ParseDatasetIndex(std::string_view text, std::string file) {
  JsonDocument doc = ParseJson(text, std::move(file));
  JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected a JSON object (the dataset index)");
  root.CheckKeys({"format", "version", "name", "streams", "levels", "demonstrations"});
  if (std::string f = root.At("format").String(); f != kDatasetFormat) {
    root.At("format").Fail(fmt::format("format \"{}\", expected \"{}\"", f, kDatasetFormat));
  }
  CheckVersion(root, "dataset format", kDatasetVersion);
  DatasetIndex index;
  if (auto n = root.Find("name")) index.name = n->String();

  JsonValue streams = root.At("streams");
  const size_t num_streams = streams.ArraySize();
  if (num_streams == 0)
    streams.Fail("expected at least one stream definition, found an empty array");
  std::set<std::string> stream_names;
  for (size_t i = 0; i < num_streams; ++i) {
    JsonValue s = streams.At(i);
    s.CheckKeys({"name", "rate_hz", "time_column", "channels"});
    StreamDefinition def;
    // A stream name is part of file names (SaveDataset: <id>.<stream>.csv).
    def.name = IdAt(s.At("name"));
    if (!stream_names.insert(def.name).second) {
      s.At("name").Fail(
          fmt::format("stream \"{}\" is defined twice, expected unique stream names", def.name));
    }
    if (auto r = s.Find("rate_hz")) def.rate_hz = r->Positive();
    def.channels = ParseChannels(s.At("channels"));
    if (auto t = s.Find("time_column")) {
      std::string column = t->Name();
      for (const auto& c : def.channels) {
        if (c.name == column) {
          t->Fail(
              fmt::format("time column \"{}\" is also a channel, expected another name", column));
        }
      }
      index.time_columns.emplace(def.name, std::move(column));
    }
    index.streams.push_back(std::move(def));
  }

  if (auto levels = root.Find("levels")) {
    for (const auto& level : levels->Keys()) {
      JsonValue names = levels->At(level);
      LabelVocabulary vocab;
      const size_t n = names.ArraySize();
      for (size_t i = 0; i < n; ++i) {
        std::string name = names.At(i).Name();
        if (vocab.Find(name))
          names.At(i).Fail(fmt::format("label \"{}\" appears twice, expected unique labels", name));
        vocab.Add(name);
      }
      // A level name is part of file names (SaveDataset: <id>.<level>.labels.csv).
      if (std::string p = IdProblem(level); !p.empty())
        names.Fail(fmt::format("level name: {}", p));
      index.levels.emplace(level, std::move(vocab));
    }
  }

  JsonValue demos = root.At("demonstrations");
  const size_t num_demos = demos.ArraySize();
  std::set<std::string> ids;
  for (size_t i = 0; i < num_demos; ++i) {
    JsonValue d = demos.At(i);
    d.CheckKeys({"id", "subject", "trial", "metadata", "streams", "labels"});
    DemonstrationEntry e;
    e.id = IdAt(d.At("id"));
    if (!ids.insert(e.id).second)
      d.At("id").Fail(
          fmt::format("demonstration id \"{}\" appears twice, expected unique ids", e.id));
    if (auto s = d.Find("subject")) e.subject = s->String();
    if (auto t = d.Find("trial")) e.trial = static_cast<int32_t>(t->Int(INT32_MIN, INT32_MAX));
    if (auto m = d.Find("metadata")) {
      for (const auto& key : m->Keys()) e.metadata[key] = MetadataText(m->At(key));
    }
    JsonValue s = d.At("streams");
    for (const auto& key : s.Keys()) {
      if (!stream_names.count(key)) {
        s.At(key).Fail(fmt::format(
            "stream \"{}\" is not defined, expected one of: {}", key,
            JoinNames(std::vector<std::string>(stream_names.begin(), stream_names.end()))));
      }
    }
    for (const auto& def : index.streams) {
      auto entry = s.Find(def.name);
      if (!entry)
        s.Fail(fmt::format("missing stream \"{}\", expected a file for every defined stream",
                           def.name));
      StreamFile sf;
      if (entry->is_string()) {
        sf.file = RelativePathAt(*entry);
      } else {
        entry->CheckKeys({"file", "rate_hz"});
        sf.file = RelativePathAt(entry->At("file"));
        if (auto r = entry->Find("rate_hz")) sf.rate_hz = r->Positive();
      }
      e.streams.emplace_back(def.name, std::move(sf));
    }
    if (auto labels = d.Find("labels")) {
      for (const auto& level : labels->Keys()) {
        JsonValue l = labels->At(level);
        if (!index.levels.count(level)) {
          l.Fail(fmt::format(
              "label level \"{}\" has no vocabulary in \"levels\", expected a declared level",
              level));
        }
        LabelFile lf;
        if (l.is_string()) {
          lf.file = RelativePathAt(l);
        } else {
          l.CheckKeys({"file", "units"});
          lf.file = RelativePathAt(l.At("file"));
          if (auto u = l.Find("units")) {
            std::string units = u->String();
            if (units != "s" && units != "frames")
              u->Fail(fmt::format("units \"{}\", expected \"s\" or \"frames\"", units));
            lf.units = ParseLabelUnits(units);
          }
        }
        e.labels.emplace(level, std::move(lf));
      }
    }
    index.demonstrations.push_back(std::move(e));
  }
  return index;
}

DatasetIndex ReadDatasetIndex(const std::string& dir) {
  const std::string path = (fs::path(dir) / kDatasetIndexFile).string();
  return ParseDatasetIndex(ReadInputFile(path, JsonReadLimits()), path);
}

Json DatasetIndexToJson(const DatasetIndex& index) {
  Json j;
  j["format"] = kDatasetFormat;
  j["version"] = kDatasetVersion;
  j["name"] = index.name;
  Json streams = Json::array();
  for (const auto& s : index.streams) {
    Json def;
    def["name"] = s.name;
    if (s.rate_hz) def["rate_hz"] = FiniteNumber(*s.rate_hz, "rate_hz");
    if (auto t = index.time_columns.find(s.name); t != index.time_columns.end())
      def["time_column"] = t->second;
    Json channels = Json::array();
    for (const auto& c : s.channels) {
      if (c.unit.empty()) {
        channels.push_back(c.name);
      } else {
        channels.push_back(Json{{"name", c.name}, {"unit", c.unit}});
      }
    }
    def["channels"] = std::move(channels);
    streams.push_back(std::move(def));
  }
  j["streams"] = std::move(streams);
  Json levels = Json::object();
  for (const auto& [level, vocab] : index.levels) levels[level] = vocab.names();
  j["levels"] = std::move(levels);
  Json demos = Json::array();
  for (const auto& e : index.demonstrations) {
    Json d;
    d["id"] = e.id;
    if (!e.subject.empty()) d["subject"] = e.subject;
    if (e.trial) d["trial"] = *e.trial;
    if (!e.metadata.empty()) d["metadata"] = e.metadata;
    Json s = Json::object();
    for (const auto& [name, sf] : e.streams) {
      if (sf.rate_hz) {
        s[name] = Json{{"file", sf.file}, {"rate_hz", FiniteNumber(*sf.rate_hz, "rate_hz")}};
      } else {
        s[name] = sf.file;
      }
    }
    d["streams"] = std::move(s);
    if (!e.labels.empty()) {
      Json l = Json::object();
      for (const auto& [level, lf] : e.labels)
        l[level] = Json{{"file", lf.file}, {"units", ToString(lf.units)}};
      d["labels"] = std::move(l);
    }
    demos.push_back(std::move(d));
  }
  j["demonstrations"] = std::move(demos);
  return j;
}

namespace {

std::vector<std::string> ChannelNames(const std::vector<Channel>& channels) {
  std::vector<std::string> names;
  for (const auto& c : channels) names.push_back(c.name);
  return names;
}

// Appends the diagnostics of `err` (or one naming `path` for other errors),
// so that parallel loops collect problems instead of throwing across threads.
void Collect(const Error& err, const std::string& path, std::vector<Diagnostic>& out) {
  if (const auto* input = dynamic_cast<const InputError*>(&err)) {
    out.insert(out.end(), input->diagnostics().begin(), input->diagnostics().end());
  } else {
    out.push_back(Diagnostic{Location{.file = path}, err.what()});
  }
}

// A file the index names must exist and be a regular file; otherwise the
// problem is the index's, reported at the JSON Pointer that names the file.
bool ReferencedFileExists(const std::string& index_path, const std::string& pointer,
                          const std::string& path, std::vector<Diagnostic>& out) {
  std::error_code ec;
  auto status = fs::status(path, ec);
  if (!ec && fs::is_regular_file(status)) return true;
  Location where{.file = index_path};
  where.json_pointer = pointer;
  out.push_back(Diagnostic{std::move(where),
                           fs::exists(status)
                               ? fmt::format("{} is not a regular file, expected a CSV file", path)
                               : fmt::format("{} does not exist, expected a CSV file", path)});
  return false;
}

// A parsed recording as a series: timestamps from its time column when it has
// one, else `rate_hz`. `rate_hint` completes the message when there is neither.
TimeSeries ToSeries(NumericTable table, std::vector<Channel> channels,
                    std::optional<double> rate_hz, const std::string& path,
                    std::string_view rate_hint, std::string_view time_column = "time") {
  if (table.time) {
    // Finite times whose span overflows (-1e308 ... 1e308) would give an
    // infinite duration and rate: refused where they are read (issue 15), so
    // `dataset check` gives one verdict with and without --json.
    const std::vector<double>& t = *table.time;
    if (!t.empty() && !std::isfinite(t.back() - t.front())) {
      ThrowInputError(
          Location{.file = path, .line = static_cast<int64_t>(t.size()) + 1, .column = 1},
          fmt::format("column \"{}\": expected times spanning a finite number of "
                      "seconds, found {} after a first time of {} (the span overflows)",
                      time_column, t.back(), t.front()));
    }
    return TimeSeries::WithTimestamps(std::move(table.values), std::move(channels),
                                      std::move(*table.time));
  }
  if (!rate_hz) {
    ThrowInputError(
        Location{.file = path, .line = 1, .column = 1},
        fmt::format("expected a first column named \"time\"{}, found neither", rate_hint));
  }
  return TimeSeries::WithRate(std::move(table.values), std::move(channels), *rate_hz);
}

// Loads one stream file and checks it against its definition.
// `time_column`: the stream's "time_column" in the index, when set.
TimeSeries LoadStream(const std::string& path, const StreamDefinition& def, const StreamFile& sf,
                      std::optional<std::string_view> time_column) {
  NumericTable table = ParseNumericCsv(ReadInputFile(path), path, time_column);
  if (table.header != ChannelNames(def.channels)) {
    const std::string time =
        table.time ? fmt::format("{},", time_column.value_or("time")) : std::string();
    ThrowInputError(Location{.file = path, .line = 1, .column = 1},
                    fmt::format("expected the channels {}{} of stream \"{}\", found {}{}", time,
                                JoinNames(ChannelNames(def.channels)), def.name, time,
                                JoinNames(table.header)));
  }
  // A stream-level rate is a default for files without a time column; a rate
  // given for this very file contradicts one.
  if (table.time && sf.rate_hz) {
    ThrowInputError(Location{.file = path, .line = 1, .column = 1},
                    "the file has a time column and the index declares a rate for it, expected "
                    "one of the two");
  }
  return ToSeries(std::move(table), def.channels, sf.rate_hz ? sf.rate_hz : def.rate_hz, path,
                  fmt::format(" or a rate_hz for stream \"{}\" in the index", def.name),
                  time_column.value_or("time"));
}

}  // namespace

Dataset LoadDataset(const std::string& dir, const LoadOptions& options) {
  return LoadIndexedDataset(dir, ReadDatasetIndex(dir), options);
}

Dataset LoadIndexedDataset(const std::string& dir, DatasetIndex index, const LoadOptions& options) {
  const auto n = static_cast<int64_t>(index.demonstrations.size());
  std::vector<Demonstration> demos(static_cast<size_t>(n));
  std::vector<std::vector<Diagnostic>> problems(static_cast<size_t>(n));
  const fs::path root(dir);
  const std::string index_path = (root / kDatasetIndexFile).string();
  ParallelFor(
      n, 0,
      [&](int64_t i) {
        const DemonstrationEntry& e = index.demonstrations[static_cast<size_t>(i)];
        Demonstration& d = demos[static_cast<size_t>(i)];
        auto& diag = problems[static_cast<size_t>(i)];
        d.id = e.id;
        d.subject = e.subject;
        d.trial = e.trial;
        d.metadata = e.metadata;
        bool streams_ok = true;
        for (size_t k = 0; k < e.streams.size(); ++k) {
          const auto& [name, sf] = e.streams[k];
          const std::string path = (root / sf.file).string();
          if (!ReferencedFileExists(
                  index_path, fmt::format("/demonstrations/{}/streams/{}", i, name), path, diag)) {
            streams_ok = false;
            continue;
          }
          try {
            const auto t = index.time_columns.find(index.streams[k].name);
            std::optional<std::string_view> time_column;
            if (t != index.time_columns.end()) time_column = t->second;
            d.streams.emplace_back(name, LoadStream(path, index.streams[k], sf, time_column));
          } catch (const Error& err) {
            Collect(err, path, diag);
            streams_ok = false;
          }
        }
        if (streams_ok) {
          for (const auto& [level, lf] : e.labels) {
            const std::string path = (root / lf.file).string();
            if (!ReferencedFileExists(index_path,
                                      fmt::format("/demonstrations/{}/labels/{}", i, level), path,
                                      diag)) {
              continue;
            }
            try {
              std::string bytes = ReadInputFile(path);
              std::vector<RawSegment> raw = ParseLabelCsv(bytes, path, lf.units);
              LabelVocabulary vocab = index.levels.at(level);  // Copy: never grown here.
              Segments segs =
                  ResolveSegments(raw, path, lf.units, d.primary_stream(), vocab, false);
              d.labels.emplace(level, segs.ToTrack(d.primary_stream().num_frames()));
            } catch (const Error& err) {
              Collect(err, path, diag);
            }
          }
        }
      },
      ProgressOf(options.reporter, "loading", n));
  std::vector<Diagnostic> all;
  for (auto& p : problems) all.insert(all.end(), p.begin(), p.end());
  if (!all.empty()) throw InputError(std::move(all));
  try {
    return Dataset(index.name, index.streams, index.levels, std::move(demos));
  } catch (const InvalidArgument& e) {
    ThrowInputError(Location{.file = (root / kDatasetIndexFile).string()}, e.what());
  }
}

namespace {

bool EndsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// The file name without .csv / .csv.gz, or "" if it is not a recording CSV.
std::string RecordingStem(const std::string& rel) {
  for (std::string_view ext : {".csv.gz", ".csv"}) {
    if (EndsWith(rel, ext)) {
      std::string stem = rel.substr(0, rel.size() - ext.size());
      if (EndsWith(stem, ".labels")) return "";
      return stem;
    }
  }
  return "";
}

struct CompiledPattern {
  std::regex regex;
  std::vector<std::string> fields;
  bool uses_path = false;
};

CompiledPattern CompilePattern(const std::string& pattern) {
  CompiledPattern out;
  out.uses_path = pattern.find('/') != std::string::npos;
  std::string re;
  for (size_t i = 0; i < pattern.size();) {
    char c = pattern[i];
    if (c == '{') {
      size_t close = pattern.find('}', i);
      if (close == std::string::npos) {
        throw InvalidArgument(
            fmt::format("pattern \"{}\": unclosed '{{' at character {}", pattern, i + 1));
      }
      std::string name = pattern.substr(i + 1, close - i - 1);
      if (name.empty() || name.find_first_not_of(
                              "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") !=
                              std::string::npos) {
        throw InvalidArgument(fmt::format(
            "pattern \"{}\": field name \"{}\", expected letters, digits or _", pattern, name));
      }
      if (std::find(out.fields.begin(), out.fields.end(), name) != out.fields.end()) {
        throw InvalidArgument(
            fmt::format("pattern \"{}\": field {{{}}} appears twice", pattern, name));
      }
      out.fields.push_back(name);
      re += name == "trial" ? "([0-9]+)" : (out.uses_path ? "([^/]+?)" : "(.+?)");
      i = close + 1;
    } else if (c == '*') {
      re += out.uses_path ? "[^/]*" : ".*";
      ++i;
    } else {
      if (std::string_view("\\^$.|?+()[]{}").find(c) != std::string_view::npos) re += '\\';
      re += c;
      ++i;
    }
  }
  out.regex = std::regex(re);
  return out;
}

// Why a folder entry that dataset init would read (a .csv or .csv.gz name:
// a recording or a label file) cannot be used, or nothing. Skipping it
// silently would drop a recording or leave one unlabelled. The entry is
// never opened: a FIFO would block the reader.
std::optional<std::string> UnusableEntry(const fs::directory_entry& entry, const std::string& rel) {
  if (!EndsWith(rel, ".csv") && !EndsWith(rel, ".csv.gz")) return std::nullopt;
  std::error_code ec;
  const fs::file_status link = entry.symlink_status(ec);
  if (ec) return "cannot inspect the file: " + ec.message();
  if (fs::is_directory(link)) return std::nullopt;  // A folder named x.csv holds files.
  const fs::file_status target = entry.status(ec);
  if (fs::is_symlink(link) && ec) {
    std::error_code read_ec;
    const std::string to = EscapedName(fs::read_symlink(entry.path(), read_ec).string());
    if (ec == std::errc::too_many_symbolic_link_levels)
      return fmt::format("a symbolic link to \"{}\" that loops, expected a CSV file", to);
    return fmt::format("a dangling symbolic link to \"{}\" ({}), expected a CSV file", to,
                       ec.message());
  }
  if (ec) return "cannot inspect the file: " + ec.message();
  if (fs::is_directory(target)) return std::nullopt;
  if (!fs::is_regular_file(target)) {
    const char* kind = fs::is_fifo(target)     ? "a FIFO (named pipe)"
                       : fs::is_socket(target) ? "a socket"
                       : fs::is_block_file(target) || fs::is_character_file(target)
                           ? "a device"
                           : "not a regular file";
    return fmt::format("{}, expected a CSV file", kind);
  }
  if (!IsUtf8(rel)) {
    return "the file name is not UTF-8 (shown escaped), expected a UTF-8 name: the index "
           "(JSON) names the file; rename it";
  }
  const std::string stem = RecordingStem(rel);
  if (std::string p = IdProblem(stem); !stem.empty() && !p.empty())
    return fmt::format("the id made of the file name: {}; rename the file", p);
  return std::nullopt;
}

}  // namespace

DatasetIndex InitDataset(const std::string& dir, const InitOptions& options) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec)) {
    ThrowInputError(Location{.file = dir},
                    "expected a folder of CSV recordings, found no such folder");
  }
  // The index must load again: its stream and level names follow the id rule.
  if (std::string p = IdProblem(options.stream); !p.empty())
    throw InvalidArgument("--stream: " + p);
  if (std::string p = IdProblem(options.level); !p.empty()) throw InvalidArgument("--level: " + p);
  if (options.time_column && options.time_column->empty())
    throw InvalidArgument("--time-column: expected a column name, found \"\"");
  std::optional<std::string_view> time_column;
  if (options.time_column) time_column = *options.time_column;
  std::optional<CompiledPattern> pattern;
  if (!options.pattern.empty()) pattern = CompilePattern(options.pattern);

  std::vector<std::string> files;   // Relative, '/'-separated, sorted.
  std::vector<Diagnostic> listing;  // Entries named like a recording or label file but unusable.
  for (auto it = fs::recursive_directory_iterator(
           root, fs::directory_options::skip_permission_denied, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    // Lexically: fs::relative would resolve a looping or dangling link.
    const std::string rel = it->path().lexically_relative(root).generic_string();
    if (auto problem = UnusableEntry(*it, rel)) {
      listing.push_back(Diagnostic{Location{.file = EscapedName(it->path().string())}, *problem});
    } else if (std::error_code type_ec;
               it->is_regular_file(type_ec) && !RecordingStem(rel).empty()) {
      files.push_back(rel);
    }
  }
  if (ec) ThrowInputError(Location{.file = dir}, "cannot list the folder: " + ec.message());
  if (!listing.empty()) {
    std::sort(listing.begin(), listing.end(),
              [](const Diagnostic& a, const Diagnostic& b) { return a.where.file < b.where.file; });
    throw InputError(std::move(listing));
  }
  std::sort(files.begin(), files.end());
  if (files.empty())
    ThrowInputError(Location{.file = dir}, "expected CSV recordings (*.csv, *.csv.gz), found none");

  const auto n = static_cast<int64_t>(files.size());
  std::vector<std::optional<TimeSeries>> series(files.size());
  std::vector<std::vector<RawSegment>> raw_labels(files.size());
  std::vector<std::string> label_files(files.size());
  std::vector<std::vector<Diagnostic>> problems(files.size());
  ParallelFor(
      n, 0,
      [&](int64_t i) {
        const auto k = static_cast<size_t>(i);
        const std::string path = (root / files[k]).string();
        try {
          NumericTable table = ParseNumericCsv(ReadInputFile(path), path, time_column);
          std::vector<Channel> channels;
          for (auto& h : table.header) channels.push_back(Channel{h, ""});
          series[k] = ToSeries(std::move(table), std::move(channels), options.rate_hz, path,
                               " (or pass --rate HZ)", time_column.value_or("time"));
        } catch (const Error& err) {
          Collect(err, path, problems[k]);
          return;
        }
        const std::string stem = RecordingStem(files[k]);
        for (std::string_view ext : {".labels.csv", ".labels.csv.gz"}) {
          const fs::path lp = root / (stem + std::string(ext));
          std::error_code exists_ec;  // Per iteration: this loop runs in parallel.
          if (fs::exists(lp, exists_ec)) {
            label_files[k] = stem + std::string(ext);
            try {
              raw_labels[k] =
                  ParseLabelCsv(ReadInputFile(lp.string()), lp.string(), options.label_units);
            } catch (const Error& err) {
              Collect(err, lp.string(), problems[k]);
            }
            break;
          }
        }
      },
      ProgressOf(options.reporter, "validating", n));

  DatasetIndex index;
  index.name = fs::absolute(root).lexically_normal().filename().string();
  if (index.name.empty())
    index.name = fs::absolute(root).lexically_normal().parent_path().filename().string();
  StreamDefinition def;
  def.name = options.stream;
  def.rate_hz = options.rate_hz;
  // The vocabulary: every label used, sorted, so it does not depend on file order.
  std::set<std::string> label_names;
  for (const auto& raw : raw_labels) {
    for (const auto& r : raw) label_names.insert(r.label);
  }
  LabelVocabulary vocab(std::vector<std::string>(label_names.begin(), label_names.end()));

  std::vector<Diagnostic> all;
  std::optional<size_t> first_good;
  for (size_t k = 0; k < files.size(); ++k) {
    const std::string path = (root / files[k]).string();
    if (!problems[k].empty()) {
      all.insert(all.end(), problems[k].begin(), problems[k].end());
      continue;
    }
    const TimeSeries& s = *series[k];
    if (!first_good) {
      first_good = k;
      def.channels = s.channels();
    } else if (s.channels() != def.channels) {
      all.push_back(
          Diagnostic{Location{.file = path, .line = 1, .column = 1},
                     fmt::format("expected the channels {} (as in {}), found {}",
                                 JoinNames(ChannelNames(def.channels)), files[*first_good],
                                 JoinNames(ChannelNames(s.channels())))});
      continue;
    }
    DemonstrationEntry e;
    const std::string stem = RecordingStem(files[k]);
    e.id = stem;
    if (pattern) {
      std::string subject_text =
          pattern->uses_path ? files[k] : fs::path(files[k]).filename().string();
      std::smatch m;
      // A pattern written for `x.csv` also matches its compressed `x.csv.gz`.
      std::string without_gz =
          EndsWith(subject_text, ".gz") ? subject_text.substr(0, subject_text.size() - 3) : "";
      if (!std::regex_match(subject_text, m, pattern->regex) &&
          (without_gz.empty() || !std::regex_match(without_gz, m, pattern->regex))) {
        all.push_back(Diagnostic{Location{.file = path},
                                 fmt::format("the name {} does not match the pattern \"{}\"",
                                             QuoteFound(subject_text), options.pattern)});
        continue;
      }
      bool fields_ok = true;
      for (size_t f = 0; f < pattern->fields.size(); ++f) {
        const std::string& field = pattern->fields[f];
        const std::string value = m[static_cast<int>(f + 1)].str();
        if (field == "subject") {
          e.subject = value;
        } else if (field == "trial") {
          if (value.size() > 9) {
            all.push_back(
                Diagnostic{Location{.file = path},
                           fmt::format("trial {}, expected an integer below 10^9", value)});
            fields_ok = false;
            break;
          }
          e.trial = std::stoi(value);
        } else {
          e.metadata[field] = value;
        }
      }
      if (!fields_ok) continue;
    }
    e.streams.emplace_back(options.stream, StreamFile{files[k], std::nullopt});
    if (!label_files[k].empty()) {
      try {
        LabelVocabulary v = vocab;
        ResolveSegments(raw_labels[k], (root / label_files[k]).string(), options.label_units, s, v,
                        false);
        e.labels.emplace(options.level, LabelFile{label_files[k], options.label_units});
      } catch (const InputError& err) {
        all.insert(all.end(), err.diagnostics().begin(), err.diagnostics().end());
        continue;
      }
    }
    index.demonstrations.push_back(std::move(e));
  }
  if (!all.empty()) throw InputError(std::move(all));
  if (options.time_column) index.time_columns.emplace(def.name, *options.time_column);
  index.streams.push_back(std::move(def));
  // The level exists as soon as one label file does, even if every file is empty.
  const bool any_labels = std::any_of(label_files.begin(), label_files.end(),
                                      [](const std::string& f) { return !f.empty(); });
  if (any_labels) index.levels.emplace(options.level, std::move(vocab));
  return index;
}

void WriteDatasetIndex(const std::string& dir, const DatasetIndex& index) {
  WriteFileAtomically((fs::path(dir) / kDatasetIndexFile).string(),
                      DumpJson(DatasetIndexToJson(index)));
}

void SaveDataset(const Dataset& dataset, const std::string& dir) {
  // Ids and stream and level names become file names: whatever built the
  // dataset (an importer, a pipeline), nothing may land outside `dir`.
  auto check_name = [](std::string_view what, const std::string& name) {
    if (std::string p = IdProblem(name); !p.empty())
      throw InvalidArgument(fmt::format("SaveDataset: {}: {}", what, p));
  };
  for (const auto& def : dataset.streams()) check_name("stream name", def.name);
  for (const auto& [level, vocab] : dataset.vocabularies()) check_name("level name", level);
  for (const Demonstration& d : dataset.demonstrations()) check_name("demonstration id", d.id);
  const fs::path root(dir);
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec) throw IoError(fmt::format("{}: cannot create the folder: {}", dir, ec.message()));
  DatasetIndex index;
  index.name = dataset.name();
  index.streams = dataset.streams();
  index.levels = dataset.vocabularies();
  for (const Demonstration& d : dataset.demonstrations()) {
    DemonstrationEntry e;
    e.id = d.id;
    e.subject = d.subject;
    e.trial = d.trial;
    e.metadata = d.metadata;
    for (const auto& [name, series] : d.streams) {
      const std::string rel = d.id + "." + name + ".csv";
      fs::create_directories((root / rel).parent_path(), ec);
      WriteTimeSeriesCsv((root / rel).string(), series);
      StreamFile sf{rel, std::nullopt};
      // A uniform series is written without a time column: its rate goes in the index.
      if (!CsvHasTimeColumn(series)) {
        const auto& def = *std::find_if(
            index.streams.begin(), index.streams.end(),
            [&stream_name = name](const StreamDefinition& s) { return s.name == stream_name; });
        if (!def.rate_hz || *def.rate_hz != *series.rate_hz()) sf.rate_hz = series.rate_hz();
      }
      e.streams.emplace_back(name, std::move(sf));
    }
    for (const auto& [level, track] : d.labels) {
      const std::string rel = d.id + "." + level + ".labels.csv";
      WriteFileAtomically((root / rel).string(),
                          FormatLabelCsv(Segments::FromTrack(track), dataset.vocabulary(level)));
      e.labels.emplace(level, LabelFile{rel, LabelUnits::kFrames});
    }
    index.demonstrations.push_back(std::move(e));
  }
  WriteDatasetIndex(dir, index);
}

void SaveDatasetFolder(const Dataset& dataset, const std::string& dir,
                       const SaveFolderOptions& options) {
  FolderTransaction folder = FolderTransaction::Begin(
      dir, {.existing = options.overwrite ? ExistingFolder::kReplace : ExistingFolder::kRefuse,
            .writer = "import",
            .content = "dataset"});
  SaveDataset(dataset, folder.path());
  folder.Commit();
}

}  // namespace apprentice::io

namespace apprentice::io {

Json DatasetSummaryToJson(const DatasetSummary& s) {
  Json j;
  j["format"] = "apprentice-dataset-summary";
  j["version"] = 1;
  j["name"] = s.name;
  j["demonstrations"] = s.demonstrations;
  j["subjects"] = s.subjects;
  j["frames"] = s.frames;
  j["duration_s"] = FiniteNumber(s.duration_s, "duration_s");
  j["missing_values"] = s.missing_values;
  Json streams = Json::array();
  for (const auto& def : s.streams) {
    Json d;
    d["name"] = def.name;
    d["channels"] = ChannelNames(def.channels);
    d["rate_hz"] = def.rate_hz ? FiniteNumber(*def.rate_hz, "rate_hz") : Json(nullptr);
    streams.push_back(std::move(d));
  }
  j["streams"] = std::move(streams);
  Json levels = Json::array();
  for (const auto& l : s.levels) {
    Json lj;
    lj["level"] = l.level;
    lj["labelled_frames"] = l.labelled_frames;
    lj["unlabelled_frames"] = l.unlabelled_frames;
    Json labels = Json::array();
    for (const auto& lab : l.labels) {
      labels.push_back(Json{{"label", lab.label},
                            {"segments", lab.segments},
                            {"frames", lab.frames},
                            {"seconds", FiniteNumber(lab.seconds, "seconds")}});
    }
    lj["labels"] = std::move(labels);
    levels.push_back(std::move(lj));
  }
  j["levels"] = std::move(levels);
  return j;
}

}  // namespace apprentice::io
