// SPDX-License-Identifier: Apache-2.0
// End to end: the built-in demonstrator's information system -> training and
// calibration -> both evaluation protocols -> report, on a small fixed-seed
// set (two objects, four subjects). The metric ranges asserted here were
// measured on this set (figures in the comments) and are wide enough for a
// change of compiler or CPU, narrow enough to catch a broken stage: each
// lower bound is far above what chance gives.

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "apprentice/demonstrator/generate_system.h"
#include "apprentice/pbd/system.h"
#include "apprentice/report/pbd_report.h"
#include "test_util.h"

namespace apprentice::pbd {
namespace {

namespace fs = std::filesystem;
using apprentice::testing::TempDir;

// Bounds of the metrics on this set (seed 11, 12 demonstrations per
// operation, 20 processes per object, one sweep of the settings search).
// Measured on 2026-12-15 (GCC 12 release), seed protocol: single-operation
// accuracy 1.00 / 1.00 (bottle_big / hammer_big), op_50 1.00 / 0.95,
// proc_classification 0.65 / 0.45, wrong_op 0.34 / 0.39, op_perfect 0.25
// overall; held-out subjects: accuracy 1.00. Chance is 1/5 and 1/3 for single
// operations; the bounds leave room for another compiler's rounding and stay
// far above chance.
constexpr double kMinOperationAccuracy = 0.85;
constexpr double kMinOp50 = 0.8;
constexpr double kMinProcClassification = 0.3;
constexpr double kMaxWrongOp = 0.55;
constexpr double kMinOpPerfect = 0.1;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// One shared set for the whole suite: generating and training take a few
// seconds.
class PbdSystemTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    root_ = *dir_ / "is";
    demonstrator::GenerateOptions g;
    g.subjects = 4;
    g.demos_per_operation = 12;
    g.processes_per_object = 20;
    g.seed = 11;
    g.objects = {"bottle_big", "hammer_big"};
    summary_ = demonstrator::GenerateInformationSystem(root_, demonstrator::DefaultConfig(),
                                                       DefaultCatalogue(), g);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static SystemOptions Options() {
    SystemOptions o;
    o.optimise.sweeps = 1;
    return o;
  }

  static TempDir* dir_;
  static std::string root_;
  static demonstrator::GeneratedSummary summary_;
};

TempDir* PbdSystemTest::dir_ = nullptr;
std::string PbdSystemTest::root_;
demonstrator::GeneratedSummary PbdSystemTest::summary_;

TEST_F(PbdSystemTest, GeneratesTheRequestedRecordings) {
  // bottle_big: 5 operations, hammer_big: 3 -> 8 x 12 demonstrations.
  EXPECT_EQ(summary_.objects, 2);
  EXPECT_EQ(summary_.operation_demonstrations, 8 * 12);
  EXPECT_EQ(summary_.processes, 2 * 20);
  const InformationSystem system = OpenInformationSystem(root_);
  ASSERT_EQ(system.objects.size(), 2u);
  EXPECT_EQ(system.object("bottle_big").processes.size(), 20u);
  EXPECT_EQ(system.object("hammer_big").operation("H").demonstrations.size(), 12u);
}

TEST_F(PbdSystemTest, LoadingBeforeTrainingSaysWhatToRun) {
  TempDir other;
  const std::string root = other / "fresh";
  demonstrator::GenerateOptions g;
  g.subjects = 2;
  g.demos_per_operation = 2;
  g.processes_per_object = 1;
  g.objects = {"taping_gun"};
  demonstrator::GenerateInformationSystem(root, demonstrator::DefaultConfig(), DefaultCatalogue(),
                                          g);
  const InformationSystem system = OpenInformationSystem(root);
  APPRENTICE_EXPECT_THROW_WITH(LoadObjectSystem(system, system.object("taping_gun")), IoError,
                               "apprentice pbd train");
}

TEST_F(PbdSystemTest, TrainsEvaluatesAndReports) {
  const InformationSystem system = OpenInformationSystem(root_);
  const SystemOptions options = Options();
  const Provenance provenance = CurrentProvenance("system_test", std::nullopt, 1);
  const auto trained = TrainInformationSystem(system, options, provenance);
  ASSERT_EQ(trained.size(), 2u);

  // Saving and loading give back the same models, confusion and settings.
  for (const auto& entry : system.objects) {
    const ObjectSystem loaded = LoadObjectSystem(system, entry);
    const ObjectSystem& t = trained.at(entry.spec.name);
    EXPECT_EQ(loaded.model.ToJson(), t.model.ToJson()) << entry.spec.name;
    EXPECT_EQ(loaded.confusion.counts, t.confusion.counts) << entry.spec.name;
    EXPECT_EQ(loaded.optimisation, t.optimisation) << entry.spec.name;
    // The search never ends below its start (it accepts strict improvements only).
    ASSERT_FALSE(t.optimisation.trace.empty());
    EXPECT_GE(t.optimisation.performance, t.optimisation.trace.front().performance);
  }

  // RecognizeProcess (pbd classify): per recording what RunProcess gives
  // (compared through the plans they make), several averaged by
  // ClassifyProcessDemonstrations.
  {
    const ObjectEntry& entry = system.object("bottle_big");
    const ObjectSystem& t = trained.at("bottle_big");
    const std::vector<LoadedProcess> processes = LoadProcesses(system, entry, {}, options);
    ASSERT_GE(processes.size(), 2u);
    const std::vector<PrimitiveRecording> two = {processes[0].recording, processes[1].recording};
    const RecognisedProcess r = RecognizeProcess(t, entry.spec, system.workbench, two, options);
    ASSERT_EQ(r.segmentations.size(), 2u);
    ASSERT_EQ(r.classifications.size(), 2u);
    std::vector<ProcessClassification> each;
    for (size_t i = 0; i < 2; ++i) {
      const ProcessResult p = RunProcess(t, entry.spec, system.workbench, processes[i], options);
      each.push_back(p.classification);
      EXPECT_EQ(MakeActionPlan(entry.spec, r.segmentations[i], r.classifications[i], two[i]),
                MakeActionPlan(entry.spec, p.segmentation, p.classification, two[i]))
          << i;
      if (i == 0) {
        const RecognisedProcess one =
            RecognizeProcess(t, entry.spec, system.workbench, {two[0]}, options);
        EXPECT_EQ(one.plan, MakeActionPlan(entry.spec, p.segmentation, p.classification, two[0]));
      }
    }
    EXPECT_EQ(r.plan,
              MakeActionPlan(entry.spec, ClassifyProcessDemonstrations(each, options.classify)));
    APPRENTICE_EXPECT_THROW_WITH(RecognizeProcess(t, entry.spec, system.workbench, {}, options),
                                 InvalidArgument, "at least one recording");
  }

  const Evaluation seed = EvaluateSeedProtocol(system, options);
  ASSERT_EQ(seed.objects.size(), 2u);
  EXPECT_EQ(seed.overall.processes, 40);
  // Chance levels: 1/5 and 1/3 for single operations; op_perfect needs the
  // exact sequence. Measured on this set (2026-12-15): see the comments.
  for (const auto& o : seed.objects) {
    SCOPED_TRACE(o.object);
    EXPECT_GT(o.operations.Accuracy(), kMinOperationAccuracy);
    EXPECT_GE(o.metrics.op_50.value(), kMinOp50);
    EXPECT_GE(o.metrics.proc_classification.value(), kMinProcClassification);
    EXPECT_LE(o.metrics.wrong_op.value(), kMaxWrongOp);
  }
  EXPECT_GE(seed.overall.op_perfect.value(), kMinOpPerfect);
  // Five repetitions per configuration: four groups of five per object.
  EXPECT_EQ(seed.overall.groups, 8);

  const Evaluation held_out = EvaluateHeldOutSubjects(system, options);
  EXPECT_EQ(held_out.overall.processes, 40);
  EXPECT_GT(held_out.operation_accuracy, kMinOperationAccuracy);

  // Determinism across thread counts.
  SystemOptions one = options;
  one.threads = 1;
  const Evaluation seed1 = EvaluateSeedProtocol(system, one);
  EXPECT_EQ(EvaluationToJson({seed1}, provenance), EvaluationToJson({seed}, provenance));

  // The report: self-contained, every section there.
  const std::string report = *dir_ / "report.html";
  report::WriteEvaluationReport(report, system, {seed, held_out}, provenance);
  const std::string html = Slurp(report);
  EXPECT_NE(html.find("Single-operation recognition"), std::string::npos);
  EXPECT_NE(html.find("Segmentation of one process"), std::string::npos);
  EXPECT_NE(html.find("Variable weights and orders"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  const nlohmann::ordered_json json = EvaluationToJson({seed, held_out}, provenance);
  EXPECT_EQ(json.at("protocols").size(), 2u);
}

}  // namespace
}  // namespace apprentice::pbd
