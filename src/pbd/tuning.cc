// SPDX-License-Identifier: Apache-2.0
// Threshold tuning by cross-validation over the training subjects (issue 21
// item 4; docs/pbd.md, "Thresholds chosen from data").
#include "apprentice/pbd/tuning.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "apprentice/io/model_file.h"
#include "information_system_files.h"

namespace apprentice::pbd {

namespace {

namespace fs = std::filesystem;
using primitives::FingerValues;
using primitives::kNumFingers;

// Criteria closer than this are equal (P and accuracy are ratios of counts;
// the tolerance only absorbs the rounding of their different sums).
constexpr double kTie = 1e-12;
constexpr size_t kNotCandidate = std::numeric_limits<size_t>::max();

constexpr std::array<std::string_view, 4> kMemberNames = {"open_max", "closed_min", "contact_min",
                                                          "strong_min"};

double Sum(const FingerValues& v) { return std::accumulate(v.begin(), v.end(), 0.0); }

// Ascending by the sum over the fingers, then finger by finger; duplicates removed.
void SortCandidates(std::vector<FingerValues>& c) {
  std::sort(c.begin(), c.end(), [](const FingerValues& a, const FingerValues& b) {
    const double sa = Sum(a), sb = Sum(b);
    return sa != sb ? sa < sb : a < b;
  });
  c.erase(std::unique(c.begin(), c.end()), c.end());
}

FingerValues Scaled(const FingerValues& v, double factor) {
  FingerValues out;
  for (size_t i = 0; i < v.size(); ++i) out[i] = v[i] * factor;
  return out;
}

FingerValues& Member(primitives::Thresholds& t, size_t m) {
  switch (m) {
    case 0:
      return t.bending.open_max;
    case 1:
      return t.bending.closed_min;
    case 2:
      return t.pressure.contact_min;
    default:
      return t.pressure.strong_min;
  }
}
const FingerValues& Member(const primitives::Thresholds& t, size_t m) {
  return Member(const_cast<primitives::Thresholds&>(t), m);
}

bool Valid(const primitives::Thresholds& t) {
  for (size_t i = 0; i < kNumFingers; ++i) {
    if (!(t.bending.closed_min[i] > t.bending.open_max[i])) return false;
    if (!(t.pressure.contact_min[i] > 0 && t.pressure.strong_min[i] > t.pressure.contact_min[i]))
      return false;
  }
  return true;
}

io::Json FingersToJson(const FingerValues& v) {
  io::Json out = io::Json::array();
  for (double x : v) out.push_back(x);
  return out;
}

// For tables and messages: four significant digits (the JSON keeps every digit).
std::string Describe(const FingerValues& v) {
  if (std::all_of(v.begin(), v.end(), [&](double x) { return x == v[0]; })) {
    return fmt::format("{:.4g}", v[0]);
  }
  return fmt::format("[{:.4g}]", fmt::join(v, ","));
}

bool Selected(const SystemOptions& options, const std::string& object) {
  return options.objects.empty() ||
         std::find(options.objects.begin(), options.objects.end(), object) != options.objects.end();
}

// The subjects of the selected objects' recordings that `filter` accepts, sorted.
std::vector<std::string> TrainingSubjects(const InformationSystem& system,
                                          const SubjectFilter& filter,
                                          const SystemOptions& options) {
  std::set<std::string> out;
  auto add = [&](const RecordingEntry& r) {
    if (filter.Accepts(r.subject)) out.insert(r.subject);
  };
  for (const auto& o : system.objects) {
    if (!Selected(options, o.spec.name)) continue;
    for (const auto& op : o.operations) {
      for (const auto& d : op.demonstrations) add(d);
    }
    for (const auto& p : o.processes) add(p.recording);
  }
  return {out.begin(), out.end()};
}

std::optional<double> Ratio(int64_t num, int64_t den) {
  if (den == 0) return std::nullopt;
  return static_cast<double>(num) / static_cast<double>(den);
}

// > 0 when `a` is better than `b`: P first, then accuracy.
int Compare(const TuningPoint& a, const TuningPoint& b) {
  auto cmp = [](const std::optional<double>& x, const std::optional<double>& y) {
    if (!x || !y) return 0;
    if (*x > *y + kTie) return 1;
    if (*y > *x + kTie) return -1;
    return 0;
  };
  if (const int c = cmp(a.performance, b.performance); c != 0) return c;
  return cmp(a.accuracy, b.accuracy);
}

// The options one grid point is scored with: its recordings in memory,
// silent (it runs on a worker thread), no nested tuning.
SystemOptions ScoringOptions(const SystemOptions& options, const RecordingsByFolder& rec,
                             const SubjectFilter& subjects) {
  SystemOptions o = options;
  o.reporter = nullptr;
  o.recordings = &rec;
  o.subjects = subjects;
  o.fold_recordings = nullptr;
  return o;
}

// Leave-one-subject-out over `subjects` (>= 2) of the recordings `rec`.
void ScoreBySubjects(TuningPoint& point, const InformationSystem& system,
                     const RecordingsByFolder& rec, const SubjectFilter& subjects,
                     const SystemOptions& options) {
  const Evaluation ev = EvaluateHeldOutSubjects(system, ScoringOptions(options, rec, subjects));
  // Per held-out subject over every object; the objects' outcomes are in fold order.
  std::map<std::string, std::vector<ProcessOutcome>> outcomes;
  std::map<std::string, std::pair<int64_t, int64_t>> recognised;  // correct, total
  std::vector<ProcessOutcome> all;
  int64_t correct = 0, total = 0;
  for (const auto& obj : ev.objects) {
    size_t next = 0;
    for (const auto& f : obj.folds) {
      auto& mine = outcomes[f.subject];
      for (int64_t k = 0; k < f.processes; ++k) mine.push_back(obj.outcomes[next++]);
      recognised[f.subject].first += f.correct;
      recognised[f.subject].second += f.demonstrations;
      correct += f.correct;
      total += f.demonstrations;
    }
    all.insert(all.end(), obj.outcomes.begin(), obj.outcomes.end());
  }
  for (const auto& [subject, counts] : recognised) {
    const auto& mine = outcomes[subject];
    point.folds.push_back({.held_out = subject,
                           .performance = ComputeMetrics(mine).performance,
                           .accuracy = Ratio(counts.first, counts.second),
                           .processes = static_cast<int64_t>(mine.size()),
                           .demonstrations = counts.second});
  }
  point.performance = ComputeMetrics(all).performance;
  point.accuracy = Ratio(correct, total);
}

// One subject: leave-one-demonstration-out. Single operations by the
// leave-one-out confusion of seed 003 Algorithm 2; each process segmented by
// models whose settings were searched over the other processes. An object
// with an operation without demonstrations is left out.
void ScoreByDemonstrations(TuningPoint& point, const InformationSystem& system,
                           const RecordingsByFolder& rec, const SubjectFilter& subjects,
                           const SystemOptions& options) {
  // TrainObject takes the set-up's variables and vocabularies from its options.
  const SystemOptions o = ScoringOptions(ForSetUp(system, options), rec, subjects);
  std::vector<ProcessOutcome> all;
  int64_t correct = 0, total = 0;
  for (const auto& obj : system.objects) {
    if (!Selected(options, obj.spec.name)) continue;
    const auto demos = LoadDemonstrations(system, obj, subjects, o);
    if (std::any_of(demos.begin(), demos.end(), [](const auto& d) { return d.empty(); })) continue;
    const auto processes = LoadProcesses(system, obj, subjects, o);
    const ObjectSystem trained = TrainObject(obj.spec, demos, processes, system.workbench, o);
    const auto c = static_cast<int64_t>(trained.confusion.counts.trace());
    const auto n = static_cast<int64_t>(trained.confusion.counts.sum());
    std::vector<ProcessOutcome> mine;
    for (size_t i = 0; i < processes.size(); ++i) {
      if (!o.optimise_settings) {
        mine.push_back(RunProcess(trained, obj.spec, system.workbench, processes[i], o).outcome);
        continue;
      }
      std::vector<LoadedProcess> others;
      for (size_t k = 0; k < processes.size(); ++k) {
        if (k != i) others.push_back(processes[k]);
      }
      const ObjectSystem without = TrainObject(obj.spec, demos, others, system.workbench, o);
      mine.push_back(RunProcess(without, obj.spec, system.workbench, processes[i], o).outcome);
    }
    point.folds.push_back({.held_out = obj.spec.name,
                           .performance = ComputeMetrics(mine).performance,
                           .accuracy = Ratio(c, n),
                           .processes = static_cast<int64_t>(mine.size()),
                           .demonstrations = n});
    all.insert(all.end(), mine.begin(), mine.end());
    correct += c;
    total += n;
  }
  point.performance = ComputeMetrics(all).performance;
  point.accuracy = Ratio(correct, total);
}

primitives::PrimitiveConfig WithPoint(const primitives::PrimitiveConfig& base,
                                      const TuningPoint& p) {
  primitives::PrimitiveConfig c = base;
  c.thresholds.bending = p.bending;
  c.thresholds.pressure = p.pressure;
  return c;
}

bool SameThresholds(const TuningPoint& a, const TuningPoint& b) {
  return a.bending.open_max == b.bending.open_max && a.bending.closed_min == b.bending.closed_min &&
         a.pressure.contact_min == b.pressure.contact_min &&
         a.pressure.strong_min == b.pressure.strong_min;
}

// The candidate index of the base's value of member m, kNotCandidate if absent.
size_t BaseIndex(const ThresholdGrid& grid, const primitives::Thresholds& base, size_t m) {
  const auto& c = grid.members[m];
  auto it = std::find(c.begin(), c.end(), Member(base, m));
  return it == c.end() ? kNotCandidate : static_cast<size_t>(it - c.begin());
}

TuningPoint MakePoint(const ThresholdGrid& grid, const primitives::Thresholds& base,
                      const std::array<size_t, 4>& index, int32_t stage) {
  primitives::Thresholds t = base;
  for (size_t m = 0; m < 4; ++m) {
    if (index[m] != kNotCandidate) Member(t, m) = grid.members[m][index[m]];
  }
  TuningPoint p;
  p.bending = t.bending;
  p.pressure = t.pressure;
  p.candidate = index;
  p.stage = stage;
  p.valid = Valid(t);
  return p;
}

io::Json OptionalNumber(const std::optional<double>& v, std::string_view what) {
  return v ? io::FiniteNumber(*v, what) : io::Json(nullptr);
}

std::string Cell(const std::optional<double>& v, int digits) {
  return v ? fmt::format("{:.{}f}", *v, digits) : std::string("–");
}

std::string TuningPath(const std::string& root) { return internal::PathIn(root, kTuningFile); }

io::Json CandidatesToJson(const std::vector<FingerValues>& c) {
  io::Json out = io::Json::array();
  for (const auto& v : c) out.push_back(FingersToJson(v));
  return out;
}

}  // namespace

ThresholdGrid DefaultThresholdGrid(const primitives::Thresholds& base) {
  // Around the configured values (the defaults, or what `primitives
  // calibrate` wrote): one step down and up per member. Bending steps keep
  // open_max < closed_min for any base with open_max < 9/16 closed_min (the
  // defaults: 30 < 33.75); pressure doubles or halves, the scale of a sensor
  // reading in other units or at another gain.
  const std::array<std::array<double, 3>, 4> factors = {{
      {2.0 / 3.0, 1.0, 4.0 / 3.0},
      {3.0 / 4.0, 1.0, 4.0 / 3.0},
      {0.5, 1.0, 2.0},
      {0.5, 1.0, 2.0},
  }};
  ThresholdGrid grid;
  for (size_t m = 0; m < 4; ++m) {
    for (double f : factors[m]) grid.members[m].push_back(Scaled(Member(base, m), f));
    SortCandidates(grid.members[m]);
  }
  return grid;
}

ThresholdGrid ParseThresholdGrid(std::string_view text, const std::string& file,
                                 const primitives::Thresholds& base) {
  const io::JsonDocument doc = io::ParseJson(text, file);
  const io::JsonValue root = doc.root();
  if (!root.is_object()) root.Fail("expected a JSON object (a threshold tuning grid)");
  root.CheckKeys({"format", "version", "search", "bending", "pressure"});
  io::CheckFormatHeader(root, kTuningGridFormat, kTuningVersion, "threshold tuning grid");
  ThresholdGrid grid = DefaultThresholdGrid(base);
  if (auto s = root.Find("search")) {
    const std::string search = s->String();
    if (search == "coordinate") {
      grid.search = ThresholdGrid::Search::kCoordinate;
    } else if (search == "joint") {
      grid.search = ThresholdGrid::Search::kJoint;
    } else {
      s->Fail(fmt::format("expected \"coordinate\" or \"joint\", found {}", QuoteFound(search)));
    }
  }
  auto read_group = [&](std::string_view group, size_t first) {
    const auto g = root.Find(group);
    if (!g) return;
    if (!g->is_object()) g->Fail("expected an object of candidate lists");
    g->CheckKeys({kMemberNames[first], kMemberNames[first + 1]});
    for (size_t m = first; m < first + 2; ++m) {
      const auto list = g->Find(kMemberNames[m]);
      if (!list) continue;
      const size_t n = list->ArraySize();
      if (n == 0 || n > kMaxTuningCandidates) {
        list->Fail(fmt::format("expected 1 to {} candidates (the limit of a grid file), found {}",
                               kMaxTuningCandidates, n));
      }
      std::vector<FingerValues> candidates;
      for (size_t k = 0; k < n; ++k) {
        const io::JsonValue c = list->At(k);
        FingerValues v{};
        if (c.is_array()) {
          const Eigen::VectorXd x = c.Vector(static_cast<Eigen::Index>(kNumFingers));
          for (size_t i = 0; i < kNumFingers; ++i) v[i] = x(static_cast<Eigen::Index>(i));
        } else {
          v.fill(c.Number());
        }
        const bool ok = m < 2 ? std::all_of(v.begin(), v.end(), [](double x) { return x >= 0; })
                              : std::all_of(v.begin(), v.end(), [](double x) { return x > 0; });
        if (!ok) {
          c.Fail(fmt::format("expected {} (a number or {} numbers, thumb to little), found {}",
                             m < 2 ? "degrees >= 0" : "newtons > 0", kNumFingers, Describe(v)));
        }
        candidates.push_back(v);
      }
      SortCandidates(candidates);
      grid.members[m] = std::move(candidates);
    }
  };
  read_group("bending", 0);
  read_group("pressure", 2);
  return grid;
}

ThresholdGrid ReadThresholdGrid(const std::string& path, const primitives::Thresholds& base) {
  return ParseThresholdGrid(io::ReadInputFile(path, io::JsonReadLimits()), path, base);
}

RawRecordings LoadRawRecordings(const InformationSystem& system, Reporter* reporter) {
  const io::DatasetIndex index = io::ReadDatasetIndex(system.root);
  const Dataset data = io::LoadDataset(system.root, {.reporter = reporter});
  std::map<std::string, size_t> by_folder;
  for (size_t i = 0; i < index.demonstrations.size(); ++i) {
    const auto& streams = index.demonstrations[i].streams;
    if (streams.empty()) continue;
    const fs::path folder = (fs::path(system.root) / streams.front().second.file).parent_path();
    by_folder.emplace(folder.lexically_normal().string(), i);
  }
  RawRecordings out;
  std::vector<Diagnostic> missing;
  auto add = [&](const RecordingEntry& r) {
    const std::string key = fs::path(r.folder).lexically_normal().string();
    auto it = by_folder.find(key);
    if (it == by_folder.end()) {
      missing.push_back(Diagnostic{
          Location{.file = internal::PathIn(system.root, io::kDatasetIndexFile)},
          fmt::format("expected an entry whose streams are in {} (the recording's raw streams, "
                      "which threshold tuning re-extracts), found none",
                      r.folder)});
      return;
    }
    out.emplace(r.folder, data.demonstrations()[it->second]);
  };
  for (const auto& o : system.objects) {
    for (const auto& op : o.operations) {
      for (const auto& d : op.demonstrations) add(d);
    }
    for (const auto& p : o.processes) add(p.recording);
  }
  if (!missing.empty()) throw InputError(std::move(missing));
  return out;
}

RecordingsByFolder ExtractRecordings(const RawRecordings& raw,
                                     const primitives::PrimitiveConfig& config,
                                     const SubjectFilter& subjects, int threads) {
  std::vector<const std::pair<const std::string, Demonstration>*> jobs;
  for (const auto& entry : raw) {
    if (subjects.Accepts(entry.second.subject)) jobs.push_back(&entry);
  }
  std::vector<PrimitiveRecording> extracted(jobs.size());
  ParallelFor(static_cast<int64_t>(jobs.size()), threads, [&](int64_t i) {
    extracted[static_cast<size_t>(i)] =
        internal::ExtractRecording(jobs[static_cast<size_t>(i)]->second, config).recording;
  });
  RecordingsByFolder out;
  for (size_t i = 0; i < jobs.size(); ++i) out.emplace(jobs[i]->first, std::move(extracted[i]));
  return out;
}

TuningResult TuneThresholds(const InformationSystem& system, const RawRecordings& raw,
                            const primitives::PrimitiveConfig& base, const ThresholdGrid& grid,
                            const SubjectFilter& subjects, const SystemOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  TuningResult result;
  result.base = base;
  result.grid = grid;
  result.subjects = TrainingSubjects(system, subjects, options);
  if (result.subjects.empty()) {
    throw InvalidArgument(
        "threshold tuning: expected recordings of at least one training "
        "subject, found none");
  }
  for (size_t m = 0; m < 4; ++m) {
    if (grid.members[m].empty()) {
      throw InvalidArgument(
          fmt::format("threshold tuning: expected candidates of {}, found none", kMemberNames[m]));
    }
  }
  result.protocol = result.subjects.size() >= 2 ? "subjects" : "demonstrations";
  // Only the training subjects' recordings are ever extracted: the fold an
  // outer evaluation holds out is never seen.
  SubjectFilter only;
  only.include = result.subjects;

  const primitives::Thresholds& t = base.thresholds;
  std::array<size_t, 4> base_index{};
  for (size_t m = 0; m < 4; ++m) base_index[m] = BaseIndex(grid, t, m);

  // Scores every point of `stage` not scored yet (in parallel), then picks
  // the stage's best.
  auto run_stage = [&](std::vector<TuningPoint> stage_points, const TuningPoint* base_point) {
    std::vector<size_t> todo;
    for (auto& p : stage_points) {
      auto same = std::find_if(result.points.begin(), result.points.end(),
                               [&](const TuningPoint& q) { return SameThresholds(p, q); });
      if (same != result.points.end()) {
        const int32_t stage = p.stage;
        const auto candidate = p.candidate;
        p = *same;
        p.stage = stage;
        p.candidate = candidate;
      } else if (p.valid) {
        todo.push_back(static_cast<size_t>(&p - stage_points.data()));
      }
    }
    ParallelFor(
        static_cast<int64_t>(todo.size()), options.threads,
        [&](int64_t i) {
          TuningPoint& p = stage_points[todo[static_cast<size_t>(i)]];
          const RecordingsByFolder rec =
              ExtractRecordings(raw, WithPoint(base, p), only, options.threads);
          if (result.subjects.size() >= 2) {
            ScoreBySubjects(p, system, rec, only, options);
          } else {
            ScoreByDemonstrations(p, system, rec, only, options);
          }
        },
        ProgressOf(options.reporter, "tuning thresholds", static_cast<int64_t>(todo.size())));
    const size_t offset = result.points.size();
    std::optional<size_t> best;
    for (size_t k = 0; k < stage_points.size(); ++k) {
      if (!stage_points[k].valid) continue;
      if (!best || Compare(stage_points[k], stage_points[*best]) > 0) best = k;
    }
    if (!best) {
      throw InvalidArgument(
          "threshold tuning: expected a valid grid point (open_max < closed_min, 0 < "
          "contact_min < strong_min for every finger), found none");
    }
    // A tie: the base point wins (then the earliest, the smallest thresholds).
    if (base_point != nullptr) {
      for (size_t k = 0; k < stage_points.size(); ++k) {
        if (stage_points[k].valid && SameThresholds(stage_points[k], *base_point) &&
            Compare(stage_points[k], stage_points[*best]) == 0) {
          best = k;
        }
      }
    }
    for (auto& p : stage_points) result.points.push_back(std::move(p));
    return offset + *best;
  };

  TuningPoint base_point = MakePoint(grid, t, base_index, 0);
  base_point.bending = t.bending;
  base_point.pressure = t.pressure;
  if (grid.search == ThresholdGrid::Search::kJoint) {
    std::vector<TuningPoint> points;
    for (size_t a = 0; a < grid.members[0].size(); ++a) {
      for (size_t b = 0; b < grid.members[1].size(); ++b) {
        for (size_t c = 0; c < grid.members[2].size(); ++c) {
          for (size_t d = 0; d < grid.members[3].size(); ++d) {
            points.push_back(MakePoint(grid, t, {a, b, c, d}, 0));
          }
        }
      }
    }
    result.chosen_point = run_stage(std::move(points), &base_point);
  } else {
    std::vector<TuningPoint> bending;
    for (size_t a = 0; a < grid.members[0].size(); ++a) {
      for (size_t b = 0; b < grid.members[1].size(); ++b) {
        bending.push_back(MakePoint(grid, t, {a, b, base_index[2], base_index[3]}, 0));
      }
    }
    const size_t first = run_stage(std::move(bending), &base_point);
    const std::array<size_t, 4> chosen_bending = result.points[first].candidate;
    primitives::Thresholds after = t;
    after.bending = result.points[first].bending;
    std::vector<TuningPoint> pressure;
    for (size_t c = 0; c < grid.members[2].size(); ++c) {
      for (size_t d = 0; d < grid.members[3].size(); ++d) {
        TuningPoint p = MakePoint(grid, after, {kNotCandidate, kNotCandidate, c, d}, 1);
        p.candidate[0] = chosen_bending[0];
        p.candidate[1] = chosen_bending[1];
        pressure.push_back(std::move(p));
      }
    }
    // Stage two's "default" keeps the base pressure with the chosen bending.
    TuningPoint stage_base = base_point;
    stage_base.bending = after.bending;
    result.chosen_point = run_stage(std::move(pressure), &stage_base);
  }
  result.chosen = WithPoint(base, result.points[result.chosen_point]);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

nlohmann::ordered_json TuningToJson(const TuningResult& result, std::string_view status,
                                    const Provenance& provenance) {
  io::Json j;
  j["format"] = kTuningFormat;
  j["version"] = kTuningVersion;
  j["provenance"] = io::ProvenanceToJson(provenance);
  j["status"] = status;
  j["protocol"] = result.protocol;
  j["subjects"] = result.subjects;
  j["criterion"] =
      "seed 003 section 4.2 performance P over the held-out processes; tie-break: "
      "single-operation recognition accuracy over the held-out demonstrations; tie: the base, "
      "then the smaller thresholds";
  j["search"] = result.grid.search == ThresholdGrid::Search::kJoint ? "joint" : "coordinate";
  j["base"] = primitives::ConfigToJson(result.base);
  io::Json grid;
  for (size_t m = 0; m < 4; ++m)
    grid[std::string(kMemberNames[m])] = CandidatesToJson(result.grid.members[m]);
  j["grid"] = std::move(grid);
  io::Json points = io::Json::array();
  for (const auto& p : result.points) {
    io::Json folds = io::Json::array();
    for (const auto& f : p.folds) {
      folds.push_back({{"held_out", f.held_out},
                       {"performance", OptionalNumber(f.performance, "fold performance")},
                       {"accuracy", OptionalNumber(f.accuracy, "fold accuracy")},
                       {"processes", f.processes},
                       {"demonstrations", f.demonstrations}});
    }
    points.push_back({{"stage", p.stage},
                      {"valid", p.valid},
                      {"bending",
                       {{"open_max", FingersToJson(p.bending.open_max)},
                        {"closed_min", FingersToJson(p.bending.closed_min)}}},
                      {"pressure",
                       {{"contact_min", FingersToJson(p.pressure.contact_min)},
                        {"strong_min", FingersToJson(p.pressure.strong_min)}}},
                      {"performance", OptionalNumber(p.performance, "performance")},
                      {"accuracy", OptionalNumber(p.accuracy, "accuracy")},
                      {"folds", std::move(folds)}});
  }
  j["points"] = std::move(points);
  j["chosen"] = result.chosen_point;
  j["thresholds"] = primitives::ConfigToJson(result.chosen).at("thresholds");
  j["seconds"] = result.seconds;
  return j;
}

std::vector<std::vector<std::string>> TuningTable(const TuningResult& result) {
  std::vector<std::vector<std::string>> rows;
  for (size_t k = 0; k < result.points.size(); ++k) {
    const TuningPoint& p = result.points[k];
    rows.push_back(
        {std::to_string(p.stage + 1),
         Describe(p.bending.open_max) + " / " + Describe(p.bending.closed_min),
         Describe(p.pressure.contact_min) + " / " + Describe(p.pressure.strong_min),
         p.valid ? Cell(p.performance, 3) : std::string("invalid"),
         p.valid && p.accuracy ? fmt::format("{:.1f}", 100 * *p.accuracy) : std::string("–"),
         k == result.chosen_point ? std::string("*") : std::string()});
  }
  return rows;
}

std::optional<primitives::PrimitiveConfig> PendingRewriteBase(const std::string& root) {
  const std::string path = TuningPath(root);
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  const io::JsonDocument doc = io::ReadJsonFile(path);
  const io::JsonValue r = doc.root();
  if (!r.is_object()) r.Fail("expected a JSON object (a threshold tuning trace)");
  io::CheckFormatHeader(r, kTuningFormat, kTuningVersion, "threshold tuning trace");
  const std::string status = r.At("status").String();
  if (status == "done") return std::nullopt;
  if (status != "rewriting") {
    r.At("status").Fail(
        fmt::format("expected \"rewriting\" or \"done\", found {}", QuoteFound(status)));
  }
  return primitives::ParseConfig(io::DumpJson(r.At("base").raw()), path + " (member base)");
}

void CheckNoPendingRewrite(const std::string& root) {
  if (!PendingRewriteBase(root)) return;
  ThrowInputError(Location{.file = TuningPath(root), .json_pointer = "/status"},
                  "status \"rewriting\": a threshold rewrite was interrupted and the recordings "
                  "may disagree with primitives.json; expected status \"done\" (rerun `apprentice "
                  "pbd train ROOT --tune-thresholds` to complete it)");
}

RewriteSummary TuneAndRewrite(const InformationSystem& system, const std::string& grid_path,
                              const SystemOptions& options, const Provenance& provenance) {
  // After an interrupted rewrite primitives.json may already hold the new
  // thresholds: the rerun tunes around the configuration that rewrite
  // started from, so it repeats the same grid and the same choice.
  const primitives::PrimitiveConfig base = PendingRewriteBase(system.root).value_or(system.config);
  const ThresholdGrid grid = grid_path.empty() ? DefaultThresholdGrid(base.thresholds)
                                               : ReadThresholdGrid(grid_path, base.thresholds);
  LogTo(options.reporter, LogLevel::kInfo, "tuning thresholds: reading the raw streams");
  const RawRecordings raw = LoadRawRecordings(system);
  RewriteSummary summary;
  summary.tuning = TuneThresholds(system, raw, base, grid, options.subjects, options);
  const std::string journal = TuningPath(system.root);
  io::WriteJsonFile(journal, TuningToJson(summary.tuning, "rewriting", provenance));

  // Every recording of the tree (not only the selected objects'): one
  // primitives.json describes them all.
  std::vector<const std::pair<const std::string, Demonstration>*> jobs;
  for (const auto& entry : raw) jobs.push_back(&entry);
  std::vector<int64_t> rewritten(jobs.size(), 0);
  const primitives::PrimitiveConfig& chosen = summary.tuning.chosen;
  ParallelFor(
      static_cast<int64_t>(jobs.size()), options.threads,
      [&](int64_t i) {
        const std::string& dir = jobs[static_cast<size_t>(i)]->first;
        const Demonstration& d = jobs[static_cast<size_t>(i)]->second;
        const RecordingInfo info =
            ReadRecordingInfo(internal::PathIn(dir, internal::kRecordingFile));
        const std::vector<TruthSegment> truth =
            ReadTruthFile(internal::PathIn(dir, internal::kTruthFile));
        for (const auto& f : internal::DerivedRecordingFiles(d, truth, info.metadata, chosen)) {
          const std::string path = internal::PathIn(dir, f.name);
          std::error_code ec;
          if (fs::exists(path, ec) && io::ReadInputFile(path) == f.text) continue;
          io::WriteFileAtomically(path, f.text);
          ++rewritten[static_cast<size_t>(i)];
        }
      },
      ProgressOf(options.reporter, "rewriting recordings", static_cast<int64_t>(jobs.size())));
  summary.recordings = static_cast<int64_t>(jobs.size());
  summary.files_rewritten = std::accumulate(rewritten.begin(), rewritten.end(), int64_t{0});
  primitives::WriteConfig(internal::PathIn(system.root, internal::kPrimitivesFile), chosen);
  io::WriteJsonFile(journal, TuningToJson(summary.tuning, "done", provenance));
  return summary;
}

Evaluation EvaluateHeldOutSubjectsTuned(const InformationSystem& system,
                                        const std::string& grid_path, const SystemOptions& options,
                                        std::map<std::string, TuningResult>* tunings) {
  const ThresholdGrid grid = grid_path.empty()
                                 ? DefaultThresholdGrid(system.config.thresholds)
                                 : ReadThresholdGrid(grid_path, system.config.thresholds);
  const RawRecordings raw = LoadRawRecordings(system);
  std::map<std::string, std::shared_ptr<const RecordingsByFolder>> cache;
  SystemOptions o = options;
  // Called once per object and fold on the calling thread; one choice per
  // held-out subject (over every object), kept for the other objects.
  o.fold_recordings = [&](const std::string& held_out) {
    if (auto it = cache.find(held_out); it != cache.end()) return it->second;
    SubjectFilter train = options.subjects;
    train.exclude.push_back(held_out);
    primitives::PrimitiveConfig chosen = system.config;
    if (!TrainingSubjects(system, train, options).empty()) {
      SystemOptions inner = options;
      inner.reporter = nullptr;
      inner.fold_recordings = nullptr;
      TuningResult r = TuneThresholds(system, raw, system.config, grid, train, inner);
      chosen = r.chosen;
      if (tunings != nullptr) (*tunings)[held_out] = std::move(r);
    }
    auto rec = std::make_shared<const RecordingsByFolder>(
        ExtractRecordings(raw, chosen, options.subjects, options.threads));
    cache.emplace(held_out, rec);
    return rec;
  };
  return EvaluateHeldOutSubjects(system, o);
}

}  // namespace apprentice::pbd
