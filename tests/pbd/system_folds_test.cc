// SPDX-License-Identifier: Apache-2.0
// Held-out subjects with an operation fewer than two subjects demonstrated
// (issue 21 item 7): the fold that holds out its only subject trains the
// object without it and counts what it could not evaluate; the other folds
// are unchanged; an object with no trainable fold is reported, not refused.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "apprentice/demonstrator/generate_system.h"
#include "apprentice/pbd/system.h"
#include "test_util.h"

namespace apprentice::pbd {
namespace {

namespace fs = std::filesystem;
using apprentice::testing::TempDir;

constexpr const char* kObject = "hammer_big";

bool Needs(const ProcessEntry& p, const std::string& code) {
  return std::any_of(p.steps.begin(), p.steps.end(),
                     [&](const ProcessStep& s) { return s.operation == code; });
}

// Deletes the demonstrations of operation `code` of every subject but `keep`
// ("" = of every subject).
void DropDemonstrations(const std::string& root, const std::string& code, const std::string& keep) {
  const InformationSystem system = OpenInformationSystem(root);
  for (const auto& d : system.object(kObject).operation(code).demonstrations) {
    if (d.subject != keep) fs::remove_all(d.folder);
  }
}

// A generated information system of kObject alone.
void Generate(const std::string& root, int subjects, int demos_per_operation, int processes) {
  demonstrator::GenerateOptions g;
  g.subjects = subjects;
  g.demos_per_operation = demos_per_operation;
  g.processes_per_object = processes;
  g.process_repetitions = 1;
  g.seed = 5;
  g.objects = {kObject};
  demonstrator::GenerateInformationSystem(root, demonstrator::DefaultConfig(), DefaultCatalogue(),
                                          g);
}

// One generated set (three subjects, two demonstrations of every operation
// each), copied into the variants the tests compare.
class HeldOutFoldsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    Generate(*dir_ / "full", 3, 6, 18);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string Copy(const std::string& name) {
    const std::string to = *dir_ / name;
    fs::copy(*dir_ / "full", to, fs::copy_options::recursive);
    return to;
  }
  static SystemOptions Options() {
    SystemOptions o;
    o.optimise_settings = false;  // equal weights: the relation below does not need the search
    return o;
  }
  static TempDir* dir_;
};

TempDir* HeldOutFoldsTest::dir_ = nullptr;

TEST_F(HeldOutFoldsTest, LeavesOutAnOperationOnlyTheHeldOutSubjectDemonstrated) {
  const InformationSystem full = OpenInformationSystem(*dir_ / "full");
  const ObjectEntry& entry = full.object(kObject);
  // The first fold holds out the first subject; the operation: one that
  // subject's processes partly need, so that the fold evaluates some.
  std::set<std::string> subject_set;
  for (const auto& d : entry.operations[0].demonstrations) subject_set.insert(d.subject);
  ASSERT_EQ(subject_set.size(), 3u);
  const std::string only = *subject_set.begin();
  int64_t only_processes = 0;
  for (const auto& p : entry.processes) only_processes += p.recording.subject == only;
  std::string code;
  Eigen::Index index = 0;
  int64_t only_needing = 0;
  for (; index < static_cast<Eigen::Index>(entry.operations.size()); ++index) {
    code = entry.operations[static_cast<size_t>(index)].code;
    only_needing = 0;
    for (const auto& p : entry.processes) {
      only_needing += p.recording.subject == only && Needs(p, code);
    }
    if (only_needing > 0 && only_needing < only_processes) break;
  }
  ASSERT_LT(index, static_cast<Eigen::Index>(entry.operations.size()))
      << "the set should have processes of " << only << " with and without an operation";
  int64_t only_demos = 0, all_demos = 0;
  for (const auto& d : entry.operation(code).demonstrations) only_demos += d.subject == only;
  for (const auto& op : entry.operations)
    all_demos += static_cast<int64_t>(op.demonstrations.size());
  ASSERT_GT(only_demos, 0);

  // `code` demonstrated by `only` alone; and by nobody.
  const std::string single = Copy("single");
  DropDemonstrations(single, code, only);
  const std::string absent = Copy("absent");
  DropDemonstrations(absent, code, "");

  const Evaluation ev = EvaluateHeldOutSubjects(OpenInformationSystem(single), Options());
  ASSERT_EQ(ev.objects.size(), 1u);
  const ObjectEvaluation& o = ev.objects[0];
  ASSERT_EQ(o.folds.size(), 3u);
  // Counted in the fold that holds `only` out, and only there.
  const FoldEvaluation& f = o.folds[0];
  EXPECT_EQ(f.subject, only);
  EXPECT_TRUE(f.evaluated);
  ASSERT_EQ(f.left_out.size(), 1u);
  EXPECT_EQ(f.left_out[0].operation, code);
  EXPECT_EQ(f.left_out[0].demonstrations, only_demos);
  EXPECT_EQ(f.left_out[0].processes, only_needing);
  EXPECT_EQ(f.left_out_processes, only_needing);
  EXPECT_EQ(f.processes, only_processes - only_needing);
  ASSERT_GT(f.processes, 0) << "the relation below compares the fold's processes";
  EXPECT_GT(f.demonstrations, 0);
  for (size_t k = 1; k < o.folds.size(); ++k) {
    EXPECT_TRUE(o.folds[k].left_out.empty()) << o.folds[k].subject;
    EXPECT_EQ(o.folds[k].left_out_processes, 0);
  }
  // Every demonstration left is recognised but the left-out ones, which are
  // never "recognised as" something else; every process but those needing it.
  const int64_t single_demos = all_demos - 2 * (3 - 1);  // two of each other subject dropped
  int64_t recognised = 0, evaluated_processes = 0;
  for (const auto& fold : o.folds) {
    recognised += fold.demonstrations;
    evaluated_processes += fold.processes;
  }
  EXPECT_EQ(static_cast<int64_t>(o.operations.counts.sum()), single_demos - only_demos);
  EXPECT_EQ(recognised, single_demos - only_demos);
  EXPECT_EQ(o.operations.counts.row(index).sum(), 0);  // only `only` demonstrated it
  EXPECT_EQ(o.metrics.processes, evaluated_processes);
  EXPECT_EQ(evaluated_processes, static_cast<int64_t>(entry.processes.size()) - only_needing);

  // The relation: the first fold is the same as in a set where nobody
  // demonstrated `code` (same training data, same candidates, same test
  // recordings); the other folds differ there, since `code` is a candidate in
  // them here. Outcomes are in fold order, so the first fold's come first.
  const Evaluation none = EvaluateHeldOutSubjects(OpenInformationSystem(absent), Options());
  const ObjectEvaluation& n = none.objects[0];
  ASSERT_EQ(n.folds.size(), 3u);
  for (const auto& fold : n.folds) {
    SCOPED_TRACE(fold.subject);
    ASSERT_EQ(fold.left_out.size(), 1u);
    EXPECT_EQ(fold.left_out[0].operation, code);
    EXPECT_EQ(fold.left_out[0].demonstrations, 0);
  }
  EXPECT_EQ(n.folds[0].left_out[0].processes, only_needing);
  EXPECT_EQ(n.folds[0].processes, f.processes);
  EXPECT_EQ(n.folds[0].demonstrations, f.demonstrations);
  // Never a candidate: nothing recognised as it anywhere.
  EXPECT_EQ(n.operations.counts.col(index).sum(), 0);
  ASSERT_GE(n.outcomes.size(), static_cast<size_t>(f.processes));
  ASSERT_GE(o.outcomes.size(), static_cast<size_t>(f.processes));
  const auto prefix = [&](const ObjectEvaluation& e) {
    return std::vector<ProcessOutcome>(e.outcomes.begin(), e.outcomes.begin() + f.processes);
  };
  const std::vector<ProcessOutcome> here = prefix(o), there = prefix(n);
  for (size_t i = 0; i < here.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(here[i].process, there[i].process);
    EXPECT_EQ(here[i].truth, there[i].truth);
    EXPECT_EQ(here[i].segmented, there[i].segmented);
    EXPECT_EQ(here[i].classified, there[i].classified);
    EXPECT_EQ(here[i].classified_locations, there[i].classified_locations);
  }
  EXPECT_EQ(ToJson(ComputeMetrics(here)), ToJson(ComputeMetrics(there)));

  // The JSON has the folds.
  const auto json = EvaluationToJson({ev}, CurrentProvenance("system_folds_test", std::nullopt, 1));
  const auto& folds = json.at("protocols").at(0).at("objects").at(0).at("folds");
  ASSERT_EQ(folds.size(), 3u);
  EXPECT_EQ(folds.at(0).at("left_out").at(0).at("operation"), code);
  EXPECT_EQ(folds.at(0).at("left_out").at(0).at("demonstrations"), only_demos);
  EXPECT_EQ(folds.at(1).at("left_out").size(), 0u);
}

TEST_F(HeldOutFoldsTest, AnObjectWithoutATrainableFoldHasMetricsWithoutCases) {
  TempDir other;
  const std::string root = other / "one";
  Generate(root, 1, 2, 2);
  const InformationSystem system = OpenInformationSystem(root);
  const Evaluation ev = EvaluateHeldOutSubjects(system, Options());
  ASSERT_EQ(ev.objects.size(), 1u);
  const ObjectEvaluation& o = ev.objects[0];
  ASSERT_EQ(o.folds.size(), 1u);
  EXPECT_FALSE(o.folds[0].evaluated);
  EXPECT_EQ(o.folds[0].left_out.size(), system.object(kObject).spec.operations.size());
  EXPECT_EQ(o.folds[0].left_out[0].demonstrations, 2);
  EXPECT_EQ(o.folds[0].left_out_processes, 2);
  EXPECT_EQ(o.metrics.processes, 0);
  EXPECT_FALSE(o.metrics.op_perfect.has_value());
  EXPECT_EQ(o.operations.counts.sum(), 0);
  EXPECT_TRUE(std::isnan(ev.operation_accuracy));
  const auto json = EvaluationToJson({ev}, CurrentProvenance("system_folds_test", std::nullopt, 1));
  const auto& p = json.at("protocols").at(0);
  EXPECT_TRUE(p.at("operation_accuracy").is_null());
  EXPECT_TRUE(p.at("objects").at(0).at("operation_accuracy").is_null());
  EXPECT_TRUE(p.at("objects").at(0).at("metrics").at("op_perfect").is_null());
  EXPECT_FALSE(p.at("objects").at(0).at("folds").at(0).at("evaluated").get<bool>());
}

}  // namespace
}  // namespace apprentice::pbd
