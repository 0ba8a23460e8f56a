// SPDX-License-Identifier: Apache-2.0
// The JIGSAWS importer (docs/formats.md section 12.1): kinematics, gesture
// transcriptions and the meta file of one task, in either layout.
#include "apprentice/io/importers.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/io/csv.h"
#include "apprentice/io/file.h"
#include "apprentice/io/text.h"
#include "import_text.h"

namespace apprentice::io {
namespace fs = std::filesystem;
using namespace import;

namespace {

// ---------------------------------------------------------------------------
// JIGSAWS names

// The JIGSAWS readme's column order: per manipulator, position (3), rotation
// matrix row by row (9), linear velocity (3), rotational velocity (3), gripper
// angle (1).
struct FieldSpec {
  const char* name;
  const char* unit;
};
constexpr std::array<FieldSpec, 19> kJigsawsFields = {{
    {"pos_x", "m"},           {"pos_y", "m"},         {"pos_z", "m"},
    {"rot_r11", "1"},         {"rot_r12", "1"},       {"rot_r13", "1"},
    {"rot_r21", "1"},         {"rot_r22", "1"},       {"rot_r23", "1"},
    {"rot_r31", "1"},         {"rot_r32", "1"},       {"rot_r33", "1"},
    {"lin_vel_x", "m/s"},     {"lin_vel_y", "m/s"},   {"lin_vel_z", "m/s"},
    {"rot_vel_x", "rad/s"},   {"rot_vel_y", "rad/s"}, {"rot_vel_z", "rad/s"},
    {"gripper_angle", "rad"},
}};
constexpr std::array<const char*, 4> kJigsawsBlocks = {"master_left", "master_right", "slave_left",
                                                       "slave_right"};

constexpr std::array<const char*, 3> kJigsawsTasks = {"Knot_Tying", "Needle_Passing", "Suturing"};

// "<Task>_<S><NNN><extension>" -> subject and trial.
struct TrialName {
  std::string id;
  std::string subject;
  int32_t trial = 0;
};

std::optional<TrialName> ParseTrialFileName(std::string_view name, std::string_view task,
                                            std::string_view extension) {
  const size_t stem_size = task.size() + 1 + 1 + 3;
  if (name.size() != stem_size + extension.size()) return std::nullopt;
  if (name.substr(0, task.size()) != task || name[task.size()] != '_') return std::nullopt;
  if (name.substr(stem_size) != extension) return std::nullopt;
  const char subject = name[task.size() + 1];
  if (subject < 'A' || subject > 'Z') return std::nullopt;
  auto trial = Digits(name.substr(task.size() + 2, 3));
  if (!trial) return std::nullopt;
  return TrialName{std::string(name.substr(0, stem_size)), std::string(1, subject),
                   static_cast<int32_t>(*trial)};
}

// Regular files of `dir`, sorted by name (directory order is arbitrary).
std::vector<fs::path> SortedFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file(ec)) files.push_back(it->path());
  }
  if (ec)
    ThrowInputError(Location{.file = dir.string()}, "cannot list the folder: " + ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

bool IsDirectory(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(fs::symlink_status(p, ec));
}

// Where the three parts of one task are, in either layout.
struct JigsawsLayout {
  fs::path kinematics;
  fs::path transcriptions;
  fs::path meta;
  JigsawsKinematicsFormat format = JigsawsKinematicsFormat::kCsv;
  std::vector<std::string> extensions;  // Accepted kinematics file endings.
};

// `root_may_be_task_folder` is false under --task all: there ROOT holds the
// tasks, and a task found nowhere else must not fall back to ROOT's own
// kinematics/AllGestures/ (another task's files).
JigsawsLayout FindJigsawsLayout(const fs::path& root, const std::string& task,
                                bool root_may_be_task_folder = true) {
  const std::string lower = Lower(task);
  JigsawsLayout layout;
  if (IsDirectory(root / "kinematics" / lower)) {
    layout.kinematics = root / "kinematics" / lower;
    layout.transcriptions = root / "transcriptions" / lower;
    layout.meta = root / "meta" / ("meta_file_" + task + ".txt");
    layout.format = JigsawsKinematicsFormat::kCsv;
    // The shared copy is gzipped; plain .csv is accepted too (ReadInputFile
    // detects gzip by its magic bytes, not by the name).
    layout.extensions = {".csv.gz", ".csv"};
    return layout;
  }
  // The original release: ROOT/<Task>/..., or ROOT is the <Task> folder.
  for (const fs::path& task_dir : {root / task, root}) {
    if (task_dir == root && !root_may_be_task_folder) break;
    if (IsDirectory(task_dir / "kinematics" / "AllGestures")) {
      layout.kinematics = task_dir / "kinematics" / "AllGestures";
      layout.transcriptions = task_dir / "transcriptions";
      layout.meta = task_dir / ("meta_file_" + task + ".txt");
      layout.format = JigsawsKinematicsFormat::kWhitespace;
      layout.extensions = {".txt"};
      return layout;
    }
  }
  ThrowInputError(Location{.file = root.string()},
                  fmt::format("expected a JIGSAWS folder with kinematics/{}/ (the shared copy) or "
                              "{}/kinematics/AllGestures/ (the original release), found neither",
                              lower, task));
}

// One trial found on disk.
struct TrialFiles {
  TrialName name;
  fs::path kinematics;
  std::optional<fs::path> transcription;
};

// The result of reading one trial.
struct TrialData {
  std::optional<TimeSeries> kinematics;
  std::vector<JigsawsSegment> segments;
};

// One task's files, listed before any kinematics is read.
struct TaskFiles {
  std::string task;  // The release's spelling.
  JigsawsLayout layout;
  std::vector<TrialFiles> trials;
  std::map<std::string, JigsawsMeta> meta;
  std::vector<std::string> without_kinematics;  // Transcriptions without kinematics.
};

// The release's spelling of `task` (any case, '_' optional), or nullopt.
std::optional<std::string> FindTaskName(std::string_view task) {
  std::string key;
  for (char c : task) {
    if (c != '_') key += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  for (const char* name : kJigsawsTasks) {
    std::string candidate;
    for (const char* p = name; *p != '\0'; ++p) {
      if (*p != '_') candidate += static_cast<char>(std::tolower(static_cast<unsigned char>(*p)));
    }
    if (key == candidate) return name;
  }
  return std::nullopt;
}

bool IsAllTasks(std::string_view task) { return Lower(task) == kJigsawsAllTasks; }

// The folder that shows a task is present under `root` (see
// JigsawsTasksPresent), or nullopt.
std::optional<fs::path> TaskEvidence(const fs::path& root, const std::string& task) {
  const std::string lower = Lower(task);
  for (const fs::path& p :
       {root / "kinematics" / lower, root / "transcriptions" / lower, root / task}) {
    if (IsDirectory(p)) return p;
  }
  return std::nullopt;
}

// ROOT's own name when ROOT is the release's <Task> folder (it has
// kinematics/AllGestures/ and is named after a task), else nullopt.
std::optional<std::string> RootTaskFolder(const fs::path& root) {
  if (!IsDirectory(root / "kinematics" / "AllGestures")) return std::nullopt;
  std::error_code ec;
  fs::path p = fs::absolute(root, ec).lexically_normal();
  if (ec) return std::nullopt;
  if (p.filename().empty()) p = p.parent_path();  // "Knot_Tying/" -> "Knot_Tying".
  return FindTaskName(p.filename().string());
}

// Lists one task's kinematics and transcriptions (in `layout`) and reads its
// meta file; every problem goes to `problems`.
TaskFiles ListTaskFiles(const std::string& task, JigsawsLayout where,
                        const JigsawsImportOptions& options, Problems& problems) {
  TaskFiles out;
  out.task = task;
  out.layout = std::move(where);
  const JigsawsLayout& layout = out.layout;
  std::vector<TrialFiles>& trials = out.trials;
  // Kinematics files: one per trial, named <Task>_<S><NNN><ext>.
  std::map<std::string, size_t> by_id;
  for (const fs::path& p : SortedFiles(layout.kinematics)) {
    const std::string name = p.filename().string();
    std::optional<TrialName> trial;
    for (const std::string& ext : layout.extensions) {
      if (!trial) trial = ParseTrialFileName(name, task, ext);
    }
    if (!trial) {
      problems.Add(Location{.file = p.string()},
                   fmt::format("expected a kinematics file named {}_<subject A-Z><trial NNN>{}, "
                               "found {}",
                               task, layout.extensions.front(), QuoteFound(name)));
      continue;
    }
    if (auto it = by_id.find(trial->id); it != by_id.end()) {
      problems.Add(Location{.file = p.string()},
                   fmt::format("expected one kinematics file for trial {}, found also {}",
                               trial->id, trials[it->second].kinematics.string()));
      continue;
    }
    by_id.emplace(trial->id, trials.size());
    trials.push_back({std::move(*trial), p, std::nullopt});
  }
  // Transcriptions: optional per trial. One without a kinematics file is
  // skipped like a kinematics file without a transcription (a partial copy of
  // the release is still usable), named in a warning.
  std::vector<std::string>& without_kinematics = out.without_kinematics;
  if (IsDirectory(layout.transcriptions)) {
    for (const fs::path& p : SortedFiles(layout.transcriptions)) {
      const std::string name = p.filename().string();
      auto trial = ParseTrialFileName(name, task, ".txt");
      if (!trial) {
        problems.Add(Location{.file = p.string()},
                     fmt::format("expected a transcription named {}_<subject A-Z><trial NNN>.txt, "
                                 "found {}",
                                 task, QuoteFound(name)));
        continue;
      }
      auto it = by_id.find(trial->id);
      if (it == by_id.end()) {
        without_kinematics.push_back(trial->id);
        continue;
      }
      trials[it->second].transcription = p;
    }
  } else if (!options.include_unlabelled) {
    problems.Add(Location{.file = layout.transcriptions.string()},
                 "expected the folder of gesture transcriptions, found none (import without "
                 "labels with the include-unlabelled option)");
  }
  std::map<std::string, JigsawsMeta>& meta = out.meta;
  if (options.require_meta || Exists(layout.meta)) {
    try {
      meta = ParseJigsawsMeta(ReadInputFile(layout.meta.string()), layout.meta.string());
    } catch (const InputError& e) {
      problems.Add(e);
    }
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------
// JIGSAWS

std::vector<Channel> JigsawsChannels() {
  std::vector<Channel> channels;
  channels.reserve(kJigsawsChannels);
  for (const char* block : kJigsawsBlocks) {
    for (const FieldSpec& f : kJigsawsFields) {
      channels.push_back({fmt::format("{}_{}", block, f.name), f.unit});
    }
  }
  return channels;
}

std::string JigsawsTaskName(std::string_view task) {
  if (auto name = FindTaskName(task)) return *name;
  throw InvalidArgument(fmt::format(
      "JIGSAWS task {}, expected knot_tying, needle_passing or suturing", QuoteFound(task)));
}

std::vector<std::string> JigsawsTasksPresent(const std::string& root) {
  std::vector<std::string> present;
  for (const char* task : kJigsawsTasks) {
    if (TaskEvidence(fs::path(root), task)) present.emplace_back(task);
  }
  if (present.empty()) {
    if (auto task = RootTaskFolder(fs::path(root))) present.push_back(*task);
  }
  return present;
}

TimeSeries ParseJigsawsKinematics(std::string_view text, const std::string& file,
                                  JigsawsKinematicsFormat format) {
  std::vector<Channel> channels = JigsawsChannels();
  if (format == JigsawsKinematicsFormat::kCsv) {
    NumericTable table = ParseNumericCsv(text, file);
    // The header must be the release's 76 names in order (any case): a file
    // with the columns in another order would silently swap the arms.
    const size_t bom = CheckUtf8Text(text, file);
    const size_t nl = text.find('\n', bom);
    std::string_view header_line =
        text.substr(bom, nl == std::string_view::npos ? std::string_view::npos : nl - bom);
    if (!header_line.empty() && header_line.back() == '\r') header_line.remove_suffix(1);
    std::vector<CsvTextField> fields = SplitCsvLine(header_line, file, 1, "header field");
    for (size_t k = 0; k < fields.size() || k < channels.size(); ++k) {
      if (k >= fields.size()) {
        ThrowInputError(
            Location{.file = file, .line = 1, .column = ColumnIn(header_line, header_line.size())},
            fmt::format("expected {} JIGSAWS columns, found {}", kJigsawsChannels, fields.size()));
      }
      if (k >= channels.size()) {
        ThrowInputError(
            Location{.file = file, .line = 1, .column = fields[k].column},
            fmt::format("expected {} JIGSAWS columns, found {}", kJigsawsChannels, fields.size()));
      }
      if (Lower(fields[k].text) != channels[k].name) {
        ThrowInputError(Location{.file = file, .line = 1, .column = fields[k].column},
                        fmt::format("expected the column {} (any case), found {}", channels[k].name,
                                    QuoteFound(fields[k].text)));
      }
    }
    if (table.values.rows() == 0) {
      ThrowInputError(Location{.file = file, .line = 2, .column = 1},
                      "expected at least one frame after the header, found none");
    }
    return TimeSeries::WithRate(std::move(table.values), std::move(channels), kJigsawsRateHz);
  }
  const size_t start = CheckUtf8Text(text, file);
  std::vector<double> values;
  int64_t rows = 0;
  int64_t blank_line = 0;  // The first blank line seen, 0 = none.
  for (const Line& line : SplitLines(text, start)) {
    auto loc = [&](int64_t column) {
      return Location{.file = file, .line = line.number, .column = column};
    };
    if (IsBlankLine(line.text)) {
      if (blank_line == 0) blank_line = line.number;
      continue;
    }
    if (blank_line != 0) {
      // Row i is frame i: skipping an inner blank line would shift every later
      // frame against the transcription.
      ThrowInputError(
          Location{.file = file, .line = blank_line, .column = 1},
          fmt::format("expected a row of {} numbers, found an empty line", kJigsawsChannels));
    }
    std::vector<Token> tokens = SplitBlanks(line.text);
    if (tokens.size() != static_cast<size_t>(kJigsawsChannels)) {
      const int64_t column = tokens.size() < static_cast<size_t>(kJigsawsChannels)
                                 ? ColumnIn(line.text, line.text.size())
                                 : ColumnIn(line.text, tokens[kJigsawsChannels].offset);
      ThrowInputError(loc(column), fmt::format("expected {} blank-separated numbers, found {}",
                                               kJigsawsChannels, tokens.size()));
    }
    for (const Token& t : tokens) {
      auto v = FiniteNumber(t.text);
      if (!v) {
        ThrowInputError(loc(ColumnIn(line.text, t.offset)),
                        fmt::format("expected a finite number, found {}", QuoteFound(t.text)));
      }
      values.push_back(*v);
    }
    ++rows;
  }
  if (rows == 0) {
    ThrowInputError(Location{.file = file, .line = 1, .column = 1},
                    fmt::format("expected rows of {} numbers, found none", kJigsawsChannels));
  }
  FrameMatrix frames(rows, kJigsawsChannels);
  std::copy(values.begin(), values.end(), frames.data());
  return TimeSeries::WithRate(std::move(frames), std::move(channels), kJigsawsRateHz);
}

std::vector<JigsawsSegment> ParseJigsawsTranscription(std::string_view text,
                                                      const std::string& file, int64_t num_frames) {
  const size_t start = CheckUtf8Text(text, file);
  std::vector<JigsawsSegment> segments;
  for (const Line& line : SplitLines(text, start)) {
    if (IsBlankLine(line.text)) continue;
    auto loc = [&](size_t offset) {
      return Location{.file = file, .line = line.number, .column = ColumnIn(line.text, offset)};
    };
    std::vector<Token> t = SplitBlanks(line.text);
    if (t.size() != 3) {
      ThrowInputError(loc(t.size() < 3 ? line.text.size() : t[3].offset),
                      fmt::format("expected 3 fields (start end Gk), found {}", t.size()));
    }
    JigsawsSegment s;
    auto first = Digits(t[0].text);
    if (!first || *first < 1) {
      ThrowInputError(loc(t[0].offset),
                      fmt::format("expected the start frame as an integer ≥ 1 (frames are "
                                  "1-based), found {}",
                                  QuoteFound(t[0].text)));
    }
    auto last = Digits(t[1].text);
    if (!last || *last < *first) {
      ThrowInputError(loc(t[1].offset),
                      fmt::format("expected the end frame as an integer ≥ the start {} (ends are "
                                  "inclusive), found {}",
                                  *first, QuoteFound(t[1].text)));
    }
    if (*last > num_frames) {
      ThrowInputError(loc(t[1].offset),
                      fmt::format("expected an end frame ≤ {} (the kinematics' frame count), "
                                  "found {}",
                                  num_frames, *last));
    }
    if (!segments.empty() && *first <= segments.back().last) {
      ThrowInputError(loc(t[0].offset),
                      fmt::format("expected a start after the previous segment's end {} "
                                  "(segments in order, without overlap), found {}",
                                  segments.back().last, *first));
    }
    std::string_view label = t[2].text;
    std::optional<int64_t> k;
    if (label.size() >= 2 && label[0] == 'G' && label[1] != '0') k = Digits(label.substr(1));
    if (!k || *k > 1000000) {
      ThrowInputError(loc(t[2].offset), fmt::format("expected a gesture label G<number>, found {}",
                                                    QuoteFound(label)));
    }
    s.first = *first;
    s.last = *last;
    s.gesture = static_cast<int32_t>(*k);
    segments.push_back(s);
  }
  return segments;
}

const std::vector<std::string>& JigsawsGrsKeys() {
  // JIGSAWS readme, meta file columns 4-9 (the modified OSATS items).
  static const std::vector<std::string> keys = {
      "grs_respect_for_tissue", "grs_suture_needle_handling", "grs_time_and_motion",
      "grs_flow_of_operation",  "grs_overall_performance",    "grs_quality_of_final_product"};
  return keys;
}

std::map<std::string, JigsawsMeta> ParseJigsawsMeta(std::string_view text,
                                                    const std::string& file) {
  const size_t start = CheckUtf8Text(text, file);
  std::map<std::string, JigsawsMeta> out;
  std::map<std::string, int64_t> first_line;
  const size_t fields = 3 + JigsawsGrsKeys().size();
  for (const Line& line : SplitLines(text, start)) {
    if (IsBlankLine(line.text)) continue;
    auto loc = [&](size_t offset) {
      return Location{.file = file, .line = line.number, .column = ColumnIn(line.text, offset)};
    };
    std::vector<Token> t = SplitBlanks(line.text);
    if (t.size() != fields) {
      ThrowInputError(loc(t.size() < fields ? line.text.size() : t[fields].offset),
                      fmt::format("expected {} fields (trial, skill level, GRS and its 6 items), "
                                  "found {}",
                                  fields, t.size()));
    }
    std::string id(t[0].text);
    if (auto [it, inserted] = first_line.emplace(id, line.number); !inserted) {
      ThrowInputError(loc(t[0].offset),
                      fmt::format("trial {} appears twice (first on line {}), expected one line "
                                  "per trial",
                                  QuoteFound(id), it->second));
    }
    JigsawsMeta m;
    if (t[1].text != "N" && t[1].text != "I" && t[1].text != "E") {
      ThrowInputError(loc(t[1].offset), fmt::format("expected the skill level N, I or E, found {}",
                                                    QuoteFound(t[1].text)));
    }
    m.skill_level = std::string(t[1].text);
    for (size_t k = 2; k < fields; ++k) {
      auto v = Digits(t[k].text);
      if (!v || *v > 1000) {
        ThrowInputError(loc(t[k].offset),
                        fmt::format("expected {} as an integer score, found {}",
                                    k == 2 ? std::string("the GRS total") : JigsawsGrsKeys()[k - 3],
                                    QuoteFound(t[k].text)));
      }
      if (k == 2) {
        m.grs = static_cast<int32_t>(*v);
      } else {
        m.grs_items.push_back(static_cast<int32_t>(*v));
      }
    }
    out.emplace(std::move(id), std::move(m));
  }
  return out;
}

Dataset ImportJigsaws(const std::string& root, const JigsawsImportOptions& options) {
  const fs::path top(root);
  const bool all = IsAllTasks(options.task);
  Problems problems;
  std::vector<TaskFiles> tasks;
  if (!all) {
    std::optional<std::string> task = FindTaskName(options.task);
    if (!task) {
      throw InvalidArgument(fmt::format(
          "JIGSAWS task {}, expected knot_tying, needle_passing or suturing (or all: every task "
          "present)",
          QuoteFound(options.task)));
    }
    tasks.push_back(ListTaskFiles(*task, FindJigsawsLayout(top, *task), options, problems));
  } else {
    // Every task present, in the release's order. A task with none of its
    // folders is absent (skipped); one with a folder but no kinematics is an
    // error naming that folder.
    for (const char* task : kJigsawsTasks) {
      std::optional<fs::path> evidence = TaskEvidence(top, task);
      if (!evidence) continue;
      std::optional<JigsawsLayout> layout;
      try {
        layout = FindJigsawsLayout(top, task, false);
      } catch (const InputError&) {
        problems.Add(Location{.file = evidence->string()},
                     fmt::format("expected the {} kinematics in kinematics/{}/ (the shared copy) "
                                 "or {}/kinematics/AllGestures/ (the original release), found "
                                 "neither",
                                 task, Lower(task), task));
        continue;
      }
      tasks.push_back(ListTaskFiles(task, std::move(*layout), options, problems));
    }
    if (tasks.empty() && problems.diagnostics.empty()) {
      if (std::optional<std::string> task = RootTaskFolder(top)) {
        tasks.push_back(ListTaskFiles(*task, FindJigsawsLayout(top, *task), options, problems));
      }
    }
    if (tasks.empty() && problems.diagnostics.empty()) {
      std::vector<std::string> looked_for;
      for (const char* task : kJigsawsTasks) {
        looked_for.push_back(fmt::format("kinematics/{}/", Lower(task)));
        looked_for.push_back(fmt::format("{}/kinematics/AllGestures/", task));
      }
      ThrowInputError(Location{.file = root},
                      fmt::format("expected at least one JIGSAWS task for --task all, found none "
                                  "(looked for {}, and for the folder itself being a task folder "
                                  "with kinematics/AllGestures/)",
                                  Join(looked_for, ", ")));
    }
  }
  problems.ThrowIfAny();

  // One trial to read: its files and its task.
  struct Selected {
    const TrialFiles* files;
    const TaskFiles* task;
  };
  std::vector<Selected> selected;
  std::vector<std::string> skipped, without_kinematics;
  for (const TaskFiles& task : tasks) {
    std::vector<std::string> task_skipped;
    for (const TrialFiles& t : task.trials) {
      if (t.transcription || options.include_unlabelled) {
        selected.push_back({&t, &task});
      } else {
        task_skipped.push_back(t.name.id);
      }
    }
    if (!task_skipped.empty()) {
      LogTo(options.reporter, LogLevel::kWarning,
            fmt::format("skipped {} trials without a transcription: {}", task_skipped.size(),
                        Join(task_skipped, ", ")));
    }
    if (!task.without_kinematics.empty()) {
      LogTo(options.reporter, LogLevel::kWarning,
            fmt::format("skipped {} transcriptions without kinematics (in {}): {}",
                        task.without_kinematics.size(), task.layout.kinematics.string(),
                        Join(task.without_kinematics, ", ")));
    }
    skipped.insert(skipped.end(), task_skipped.begin(), task_skipped.end());
    without_kinematics.insert(without_kinematics.end(), task.without_kinematics.begin(),
                              task.without_kinematics.end());
  }
  if (options.skipped != nullptr) *options.skipped = skipped;
  if (options.skipped_without_kinematics != nullptr) {
    *options.skipped_without_kinematics = without_kinematics;
  }

  // Trials load in parallel (all tasks in one loop); each keeps its own
  // problems, merged in trial order.
  const auto n = static_cast<int64_t>(selected.size());
  std::vector<TrialData> data(selected.size());
  std::vector<std::vector<Diagnostic>> trial_problems(selected.size());
  ParallelFor(
      n, 0,
      [&](int64_t i) {
        const auto k = static_cast<size_t>(i);
        const TrialFiles& t = *selected[k].files;
        try {
          const std::string file = t.kinematics.string();
          data[k].kinematics =
              ParseJigsawsKinematics(ReadInputFile(file), file, selected[k].task->layout.format);
          if (t.transcription) {
            const std::string tfile = t.transcription->string();
            data[k].segments = ParseJigsawsTranscription(ReadInputFile(tfile), tfile,
                                                         data[k].kinematics->num_frames());
          }
        } catch (const InputError& e) {
          trial_problems[k] = e.diagnostics();
        }
      },
      ProgressOf(options.reporter, "importing", n));
  for (size_t k = 0; k < selected.size(); ++k) {
    for (const Diagnostic& d : trial_problems[k]) problems.diagnostics.push_back(d);
    const TaskFiles& task = *selected[k].task;
    if (options.require_meta && !task.meta.contains(selected[k].files->name.id)) {
      problems.Add(
          Location{.file = task.layout.meta.string()},
          fmt::format("expected a line for trial {}, found none", selected[k].files->name.id));
    }
  }
  problems.ThrowIfAny();

  // The vocabulary: the gestures of the transcriptions read, by number (G1,
  // G11, G12, ... -- numeric, not lexical, order). Under --task all it is the
  // union over the tasks: a gesture number is one label in every task (the
  // JIGSAWS readme defines G1-G15 once for all three), which is what lets one
  // model share G1, G11, ... between tasks (issue 16).
  std::set<int32_t> gestures;
  for (const TrialData& d : data) {
    for (const JigsawsSegment& s : d.segments) gestures.insert(s.gesture);
  }
  LabelVocabulary vocabulary;
  std::map<int32_t, int32_t> id_of;
  for (int32_t g : gestures) id_of[g] = vocabulary.Add(fmt::format("G{}", g));
  // The task level (--task all only): the tasks of the imported trials, in
  // the release's order.
  LabelVocabulary task_vocabulary;
  std::map<std::string, int32_t> task_id;
  if (all) {
    for (const Selected& s : selected) {
      if (!task_id.contains(s.task->task))
        task_id[s.task->task] = task_vocabulary.Add(s.task->task);
    }
  }

  std::vector<Demonstration> demonstrations;
  demonstrations.reserve(selected.size());
  for (size_t k = 0; k < selected.size(); ++k) {
    const TrialFiles& t = *selected[k].files;
    const TaskFiles& task = *selected[k].task;
    Demonstration d;
    // The id keeps the release's task prefix, so ids are unique across tasks.
    d.id = t.name.id;
    d.subject = t.name.subject;
    d.trial = t.name.trial;
    d.metadata["task"] = task.task;
    if (auto it = task.meta.find(d.id); it != task.meta.end()) {
      d.metadata["skill_level"] = it->second.skill_level;
      d.metadata["grs"] = std::to_string(it->second.grs);
      for (size_t j = 0; j < JigsawsGrsKeys().size(); ++j) {
        d.metadata[JigsawsGrsKeys()[j]] = std::to_string(it->second.grs_items[j]);
      }
    }
    const int64_t frames = data[k].kinematics->num_frames();
    // Transcriptions are 1-based inclusive; tracks are 0-based. Frames no
    // segment covers stay unlabelled (JIGSAWS leaves idle starts and ends).
    std::vector<int32_t> track(static_cast<size_t>(frames), kUnlabelled);
    for (const JigsawsSegment& s : data[k].segments) {
      std::fill(track.begin() + (s.first - 1), track.begin() + s.last, id_of.at(s.gesture));
    }
    d.labels.emplace("gesture", LabelTrack(std::move(track)));
    if (all) {
      // Every frame of a trial belongs to its task, also the frames no
      // gesture covers: the task is known for the whole recording.
      d.labels.emplace(kJigsawsTaskLevel, LabelTrack(std::vector<int32_t>(
                                              static_cast<size_t>(frames), task_id.at(task.task))));
    }
    d.streams.emplace_back("kinematics", std::move(*data[k].kinematics));
    demonstrations.push_back(std::move(d));
  }
  StreamDefinition def{"kinematics", JigsawsChannels(), kJigsawsRateHz};
  std::map<std::string, LabelVocabulary> levels = {{"gesture", std::move(vocabulary)}};
  if (all) levels.emplace(kJigsawsTaskLevel, std::move(task_vocabulary));
  return Dataset(all ? std::string(kJigsawsAllDatasetName) : "jigsaws-" + Lower(tasks[0].task),
                 {std::move(def)}, std::move(levels), std::move(demonstrations));
}

}  // namespace apprentice::io
