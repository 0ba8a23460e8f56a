// SPDX-License-Identifier: Apache-2.0
// Threshold tuning (pbd/tuning.h): the grid choice against brute force over
// information systems generated with each point's thresholds, the held-out
// subject never seen, the rewrite against a fresh generate, recovery from an
// interrupted rewrite, thread-count independence and the grid file's errors.

#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "apprentice/demonstrator/generate_system.h"
#include "apprentice/io/file.h"
#include "apprentice/io/json.h"
#include "apprentice/pbd/tuning.h"
#include "test_util.h"

namespace apprentice::pbd {
namespace {

namespace fs = std::filesystem;
using apprentice::testing::TempDir;

constexpr const char* kObject = "hammer_big";

// Two bending and two pressure candidates, every combination (4 points).
constexpr const char* kJointGrid = R"({"format": "apprentice-pbd-tuning-grid", "version": 1,
  "search": "joint",
  "bending": {"open_max": [20, 30], "closed_min": [60]},
  "pressure": {"contact_min": [0.25, 0.5], "strong_min": [5]}})";

// Bending as the joint grid, pressure absent: the default candidates around
// the base (x 1/2, 1, 2), so the base decides the grid.
constexpr const char* kBendingOnlyGrid = R"({"format": "apprentice-pbd-tuning-grid", "version": 1,
  "bending": {"open_max": [20, 30], "closed_min": [60]}})";

void Generate(const std::string& root, int subjects, int demos, int processes,
              const primitives::PrimitiveConfig& config = {}) {
  demonstrator::GenerateOptions g;
  g.subjects = subjects;
  g.demos_per_operation = demos;
  g.processes_per_object = processes;
  g.process_repetitions = 1;
  g.seed = 11;
  g.objects = {kObject};
  demonstrator::GenerateInformationSystem(root, demonstrator::DefaultConfig(), DefaultCatalogue(),
                                          g, config);
}

SystemOptions Options(int threads = 0) {
  SystemOptions o;
  o.optimise_settings = false;  // equal weights: fast, and the choice does not need the search
  o.threads = threads;
  return o;
}

ThresholdGrid Grid(const char* text, const primitives::Thresholds& base = {}) {
  return ParseThresholdGrid(text, "grid.json", base);
}

primitives::PrimitiveConfig WithThresholds(const TuningPoint& p) {
  primitives::PrimitiveConfig c;
  c.thresholds.bending = p.bending;
  c.thresholds.pressure = p.pressure;
  return c;
}

// Every regular file under `root`, relative, sorted.
std::set<std::string> Files(const std::string& root) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) out.insert(fs::relative(e.path(), root).string());
  }
  return out;
}

// `a` and `b` hold the same recordings and configuration, byte for byte
// (dataset.json names its folder; models, configuration and the trace are
// training's).
void ExpectSameTree(const std::string& a, const std::string& b) {
  std::set<std::string> fa = Files(a), fb = Files(b);
  std::erase_if(fa, [](const std::string& f) {
    return f == "dataset.json" || f == kTuningFile || f.find("/models/") != std::string::npos ||
           f.find("/configuration/") != std::string::npos;
  });
  std::erase_if(fb, [](const std::string& f) { return f == "dataset.json"; });
  ASSERT_EQ(fa, fb);
  for (const auto& f : fa) {
    EXPECT_EQ(io::ReadInputFile((fs::path(a) / f).string()),
              io::ReadInputFile((fs::path(b) / f).string()))
        << f;
  }
}

class TuningTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    Generate(*dir_ / "three", 3, 6, 9);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string Copy(const std::string& name) {
    const std::string to = *dir_ / name;
    fs::copy(*dir_ / "three", to, fs::copy_options::recursive);
    return to;
  }
  static TempDir* dir_;
};

TempDir* TuningTest::dir_ = nullptr;

TEST_F(TuningTest, ChoiceEqualsBruteForceOverGeneratedSystems) {
  const InformationSystem system = OpenInformationSystem(*dir_ / "three");
  const RawRecordings raw = LoadRawRecordings(system);
  const TuningResult r =
      TuneThresholds(system, raw, system.config, Grid(kJointGrid), {}, Options());
  ASSERT_EQ(r.points.size(), 4u);
  EXPECT_EQ(r.protocol, "subjects");
  EXPECT_EQ(r.subjects, (std::vector<std::string>{"s1", "s2", "s3"}));
  // Brute force: an information system written with each point's thresholds,
  // evaluated by held-out subjects from its files.
  std::optional<size_t> best;
  std::vector<std::pair<double, double>> criteria;
  for (size_t k = 0; k < r.points.size(); ++k) {
    const TuningPoint& p = r.points[k];
    const std::string root = *dir_ / fmt::format("brute-{}", k);
    Generate(root, 3, 6, 9, WithThresholds(p));
    const Evaluation ev = EvaluateHeldOutSubjects(OpenInformationSystem(root), Options());
    double correct = 0, total = 0;
    for (const auto& o : ev.objects) {
      correct += o.operations.counts.trace();
      total += o.operations.counts.sum();
    }
    ASSERT_TRUE(ev.overall.performance.has_value());
    ASSERT_TRUE(p.performance.has_value() && p.accuracy.has_value());
    EXPECT_NEAR(*p.performance, *ev.overall.performance, 1e-12) << k;
    EXPECT_NEAR(*p.accuracy, correct / total, 1e-12) << k;
    ASSERT_EQ(p.folds.size(), 3u);
    criteria.emplace_back(*ev.overall.performance, correct / total);
    auto better = [&](size_t a, size_t b) {
      if (criteria[a].first != criteria[b].first) return criteria[a].first > criteria[b].first;
      return criteria[a].second > criteria[b].second;
    };
    if (!best || better(k, *best)) best = k;
  }
  // The base (30 / 60, 0.5 / 5) wins a tie; else the first (smallest) best.
  const size_t base = 3;
  EXPECT_EQ(r.points[base].bending.open_max[0], 30);
  EXPECT_EQ(r.points[base].pressure.contact_min[0], 0.5);
  if (criteria[base] == criteria[*best]) best = base;
  EXPECT_EQ(r.chosen_point, *best);
  EXPECT_EQ(r.chosen.thresholds.bending.open_max, r.points[*best].bending.open_max);
  EXPECT_EQ(r.chosen.thresholds.pressure.contact_min, r.points[*best].pressure.contact_min);
}

TEST_F(TuningTest, HeldOutSubjectIsNeverSeen) {
  const InformationSystem system = OpenInformationSystem(*dir_ / "three");
  RawRecordings raw = LoadRawRecordings(system);
  const ThresholdGrid grid = Grid(kJointGrid);
  const SubjectFilter without_s3{.exclude = {"s3"}};
  const SubjectFilter without_s1{.exclude = {"s1"}};
  const TuningResult before =
      TuneThresholds(system, raw, system.config, grid, without_s3, Options());
  const TuningResult control =
      TuneThresholds(system, raw, system.config, grid, without_s1, Options());
  EXPECT_EQ(before.subjects, (std::vector<std::string>{"s1", "s2"}));
  // s3's recordings now hold another recording's streams.
  const Demonstration* donor = nullptr;
  for (const auto& [folder, d] : raw) {
    if (d.subject == "s1" && folder.find("/processes/") != std::string::npos) donor = &d;
  }
  ASSERT_NE(donor, nullptr);
  const auto streams = donor->streams;
  int altered = 0;
  for (auto& [folder, d] : raw) {
    if (d.subject != "s3") continue;
    d.streams = streams;
    ++altered;
  }
  ASSERT_GT(altered, 0);
  const TuningResult after =
      TuneThresholds(system, raw, system.config, grid, without_s3, Options());
  const TuningResult control_after =
      TuneThresholds(system, raw, system.config, grid, without_s1, Options());
  const Provenance none;
  auto strip = [&](const TuningResult& r) {
    io::Json j = TuningToJson(r, "done", none);
    j.erase("seconds");
    return j;
  };
  EXPECT_EQ(strip(before), strip(after));
  // The control, which trains on s3, does see the change.
  EXPECT_NE(strip(control), strip(control_after));
}

// Halves the pressure columns (press_*) of `folder`/glove.csv on disk.
void HalvePressure(const std::string& folder) {
  const std::string path = (fs::path(folder) / "glove.csv").string();
  std::istringstream in(io::ReadInputFile(path));
  std::string line, out;
  std::vector<bool> pressure;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream row(line);
    for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
    if (pressure.empty()) {
      for (const auto& f : fields) pressure.push_back(f.rfind("press_", 0) == 0);
    } else {
      for (size_t i = 0; i < fields.size(); ++i) {
        if (pressure[i] && !fields[i].empty()) {
          fields[i] = fmt::format("{}", 0.5 * std::stod(fields[i]));
        }
      }
    }
    out += fmt::format("{}\n", fmt::join(fields, ","));
  }
  io::WriteFileAtomically(path, out);
}

TEST_F(TuningTest, EvaluationFoldChoiceIgnoresTheHeldOutSubject) {
  const std::string root = Copy("altered");
  const std::string grid = *dir_ / "joint-grid.json";
  io::WriteFileAtomically(grid, kJointGrid);
  std::map<std::string, TuningResult> before, after;
  (void)EvaluateHeldOutSubjectsTuned(OpenInformationSystem(root), grid, Options(), &before);
  ASSERT_EQ(before.size(), 3u);
  const InformationSystem system = OpenInformationSystem(root);
  int altered = 0;
  for (const auto& o : system.objects) {
    for (const auto& op : o.operations) {
      for (const auto& d : op.demonstrations) {
        if (d.subject != "s3") continue;
        HalvePressure(d.folder);
        ++altered;
      }
    }
    for (const auto& p : o.processes) {
      if (p.recording.subject != "s3") continue;
      HalvePressure(p.recording.folder);
      ++altered;
    }
  }
  ASSERT_GT(altered, 0);
  (void)EvaluateHeldOutSubjectsTuned(OpenInformationSystem(root), grid, Options(), &after);
  const Provenance none;
  auto strip = [&](const TuningResult& r) {
    io::Json j = TuningToJson(r, "done", none);
    j.erase("seconds");
    return j;
  };
  EXPECT_EQ(before.at("s3").subjects, (std::vector<std::string>{"s1", "s2"}));
  EXPECT_EQ(strip(before.at("s3")), strip(after.at("s3")));
  // The folds that train on s3 see the change.
  EXPECT_NE(strip(before.at("s1")), strip(after.at("s1")));
}

TEST_F(TuningTest, ResultDoesNotDependOnThreads) {
  const InformationSystem system = OpenInformationSystem(*dir_ / "three");
  const RawRecordings raw = LoadRawRecordings(system);
  const ThresholdGrid grid = Grid(kBendingOnlyGrid);
  const TuningResult one = TuneThresholds(system, raw, system.config, grid, {}, Options(1));
  const TuningResult two = TuneThresholds(system, raw, system.config, grid, {}, Options(2));
  // Coordinate search: 2 bending points, then 9 pressure points (one shared).
  EXPECT_EQ(one.points.size(), 11u);
  const Provenance none;
  io::Json a = TuningToJson(one, "done", none), b = TuningToJson(two, "done", none);
  a.erase("seconds");
  b.erase("seconds");
  EXPECT_EQ(a, b);
}

TEST_F(TuningTest, RewriteEqualsFreshGenerateAndRecoversFromInterruption) {
  const std::string root = Copy("rewrite");
  const std::string grid = *dir_ / "bending-grid.json";
  io::WriteFileAtomically(grid, kBendingOnlyGrid);
  const Provenance none;
  const RewriteSummary s = TuneAndRewrite(OpenInformationSystem(root), grid, Options(), none);
  EXPECT_NO_THROW(CheckNoPendingRewrite(root));
  const std::string fresh = *dir_ / "fresh";
  Generate(fresh, 3, 6, 9, s.tuning.chosen);
  const bool changed =
      s.tuning.chosen.thresholds.bending.open_max != primitives::BendingThresholds{}.open_max ||
      s.tuning.chosen.thresholds.pressure.contact_min !=
          primitives::PressureThresholds{}.contact_min ||
      s.tuning.chosen.thresholds.pressure.strong_min != primitives::PressureThresholds{}.strong_min;
  EXPECT_EQ(s.files_rewritten > 0, changed);
  EXPECT_EQ(s.recordings, 6 * 3 + 9);
  ExpectSameTree(root, fresh);
  const io::JsonDocument trace = io::ReadJsonFile((fs::path(root) / kTuningFile).string());
  EXPECT_EQ(trace.root().At("status").String(), "done");
  EXPECT_EQ(trace.root().At("chosen").Int(), static_cast<int64_t>(s.tuning.chosen_point));

  // An interruption after primitives.json was written: the journal still says
  // "rewriting" and half the recordings hold the original files again.
  io::Json journal = trace.root().raw();
  journal["status"] = "rewriting";
  io::WriteFileAtomically((fs::path(root) / kTuningFile).string(), io::DumpJson(journal));
  const InformationSystem original = OpenInformationSystem(*dir_ / "three");
  int restored = 0;
  for (const auto& op : original.object(kObject).operations) {
    for (const auto& d : op.demonstrations) {
      if (restored++ % 2 != 0) continue;
      const fs::path to = fs::path(root) / fs::relative(d.folder, original.root);
      for (const auto& f : fs::directory_iterator(d.folder)) {
        fs::copy_file(f.path(), to / f.path().filename(), fs::copy_options::overwrite_existing);
      }
    }
  }
  EXPECT_THROW(CheckNoPendingRewrite(root), InputError);
  ASSERT_TRUE(PendingRewriteBase(root).has_value());
  EXPECT_EQ(primitives::ConfigToJson(*PendingRewriteBase(root)),
            primitives::ConfigToJson(original.config));
  // The rerun tunes around the journal's base (not the new primitives.json),
  // so it repeats the choice and completes the rewrite.
  const RewriteSummary again = TuneAndRewrite(OpenInformationSystem(root), grid, Options(), none);
  EXPECT_EQ(primitives::ConfigToJson(again.tuning.chosen),
            primitives::ConfigToJson(s.tuning.chosen));
  EXPECT_NO_THROW(CheckNoPendingRewrite(root));
  ExpectSameTree(root, fresh);
}

TEST(Tuning, OneSubjectLeavesOneDemonstrationOut) {
  TempDir dir;
  Generate(dir / "one", 1, 4, 3);
  const InformationSystem system = OpenInformationSystem(dir / "one");
  SystemOptions options = Options();
  options.optimise_settings = true;  // each process: settings searched over the others
  options.optimise.sweeps = 1;
  options.optimise.max_moves = 1;
  const TuningResult r =
      TuneThresholds(system, LoadRawRecordings(system), system.config,
                     Grid(R"({"format": "apprentice-pbd-tuning-grid", "version": 1,
                              "search": "joint", "bending": {"open_max": [30], "closed_min": [60]},
                              "pressure": {"contact_min": [0.5], "strong_min": [2.5, 5]}})"),
                     {}, options);
  EXPECT_EQ(r.protocol, "demonstrations");
  ASSERT_EQ(r.points.size(), 2u);
  for (const auto& p : r.points) {
    ASSERT_EQ(p.folds.size(), 1u);
    EXPECT_EQ(p.folds[0].held_out, kObject);
    EXPECT_EQ(p.folds[0].processes, 3);
    EXPECT_TRUE(p.performance.has_value());
    EXPECT_TRUE(p.accuracy.has_value());
  }
}

TEST(Tuning, DefaultGridIsThreeByThreeAroundTheBase) {
  primitives::Thresholds base;
  const ThresholdGrid g = DefaultThresholdGrid(base);
  EXPECT_EQ(g.search, ThresholdGrid::Search::kCoordinate);
  EXPECT_EQ(g.members[0].front()[0], 20);
  EXPECT_EQ(g.members[0].back()[0], 40);
  EXPECT_EQ(g.members[1].front()[0], 45);
  EXPECT_EQ(g.members[1].back()[0], 80);
  EXPECT_EQ(g.members[2].front()[0], 0.25);
  EXPECT_EQ(g.members[3].back()[0], 10);
  for (const auto& m : g.members) EXPECT_EQ(m.size(), 3u);
}

TEST(Tuning, GridFileErrorsNameTheValue) {
  auto message = [](const std::string& text) {
    try {
      (void)ParseThresholdGrid(text, "g.json", {});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string head = R"({"format": "apprentice-pbd-tuning-grid", "version": 1, )";
  EXPECT_THAT(message(head + R"("search": "random"})"),
              ::testing::HasSubstr("g.json:/search: expected \"coordinate\" or \"joint\""));
  EXPECT_THAT(message(head + R"("pressure": {"contact_min": [0]}})"),
              ::testing::HasSubstr("/pressure/contact_min/0: expected newtons > 0"));
  EXPECT_THAT(message(head + R"("bending": {"open_max": []}})"),
              ::testing::HasSubstr("/bending/open_max: expected 1 to 16 candidates"));
  EXPECT_THAT(message(head + R"("bending": {"open_max": [[1, 2]]}})"),
              ::testing::HasSubstr("/bending/open_max/0"));
  EXPECT_THAT(message(head + R"("bending": {"open": [1]}})"), ::testing::HasSubstr("open"));
  EXPECT_THAT(message(R"({"format": "other", "version": 1})"), ::testing::HasSubstr("format"));
}

}  // namespace
}  // namespace apprentice::pbd
