// SPDX-License-Identifier: Apache-2.0
// Tests of the protocol runner: outcomes in fold order whatever the thread
// count, the lowest fold's exception rethrown, progress on the calling thread
// only, the combination of fold outcomes (trials back in dataset order,
// seconds summed, pooled scores), the archive's split protocol and the gate
// that refuses a protocol the dataset cannot be split by.

#include "apprentice/eval/protocol.h"

#include <atomic>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "../test_util.h"
#include "../thread_communicator.h"

namespace apprentice::eval {
namespace {

std::vector<Fold> NumberedFolds(int n) {
  std::vector<Fold> folds;
  for (int f = 0; f < n; ++f) folds.push_back({.name = "fold " + std::to_string(f)});
  return folds;
}

class RecordingReporter : public Reporter {
 public:
  void Log(LogLevel, std::string_view) override {}
  void Progress(std::string_view task, int64_t done, int64_t total) override {
    if (std::this_thread::get_id() != caller) off_thread = true;
    tasks.emplace_back(task);
    calls.push_back(done);
    last_total = total;
  }
  std::thread::id caller = std::this_thread::get_id();
  bool off_thread = false;
  std::vector<std::string> tasks;
  std::vector<int64_t> calls;
  int64_t last_total = 0;
};

TEST(RunFolds, OutcomesInFoldOrderForAnyThreadCount) {
  const std::vector<Fold> folds = NumberedFolds(23);
  std::vector<std::string> expected;
  for (const Fold& f : folds) expected.push_back(f.name + " done");
  for (int threads : {1, 2, 4, 7}) {
    RecordingReporter reporter;
    const std::vector<std::string> got =
        RunFolds(folds, {.threads = threads, .reporter = &reporter, .task = "fold"},
                 [](const Fold& f) { return f.name + " done"; });
    EXPECT_EQ(got, expected) << threads;
    EXPECT_FALSE(reporter.off_thread) << threads;
    ASSERT_FALSE(reporter.calls.empty());
    EXPECT_EQ(reporter.calls.back(), 23);
    EXPECT_EQ(reporter.last_total, 23);
    for (size_t i = 1; i < reporter.calls.size(); ++i) {
      EXPECT_GT(reporter.calls[i], reporter.calls[i - 1]);
    }
    for (const std::string& t : reporter.tasks) EXPECT_EQ(t, "fold");
  }
}

TEST(RunFolds, RethrowsTheLowestFoldsErrorAfterRunningAll) {
  const std::vector<Fold> folds = NumberedFolds(9);
  std::atomic<int> ran{0};
  try {
    RunFolds(folds, {.threads = 3}, [&](const Fold& f) {
      ++ran;
      if (f.name == "fold 6" || f.name == "fold 2") throw std::runtime_error(f.name);
      return 0;
    });
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "fold 2");
  }
  EXPECT_EQ(ran.load(), 9);
  EXPECT_TRUE(RunFolds(std::vector<Fold>{}, {}, [](const Fold&) { return 1; }).empty());
}

TEST(RunFolds, StartsTheLargestTrainingSetFirstAndKeepsFoldOrder) {
  // Training sizes 1, 3, 2, 3, 0: run 1, 3 (tie: fold order), 2, 0, 4.
  std::vector<Fold> folds = NumberedFolds(5);
  for (size_t f = 0; f < folds.size(); ++f)
    folds[f].train.resize(std::vector<size_t>{1, 3, 2, 3, 0}[f]);
  std::vector<std::string> started;
  const std::vector<std::string> got = RunFolds(folds, {.threads = 1}, [&](const Fold& f) {
    started.push_back(f.name);
    return f.name;
  });
  EXPECT_EQ(started, (std::vector<std::string>{"fold 1", "fold 3", "fold 2", "fold 0", "fold 4"}));
  EXPECT_EQ(got, (std::vector<std::string>{"fold 0", "fold 1", "fold 2", "fold 3", "fold 4"}));
  // The lowest fold's error, though fold 3 failed first.
  try {
    RunFolds(folds, {.threads = 1}, [&](const Fold& f) -> int {
      if (f.name == "fold 3" || f.name == "fold 2") throw std::runtime_error(f.name);
      return 0;
    });
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "fold 2");
  }
}

TEST(CombineFolds, SegmentationTrialsInDatasetOrderAndWallSecondsLeftAlone) {
  SegmentationResult result;
  result.vocabulary = LabelVocabulary({"a", "b"});
  std::vector<SegmentationFoldOutcome> outcomes(2);
  outcomes[0].fold.name = "first";
  outcomes[0].fold.seconds = {{"svm", 1.0}, {"hmm", 0.5}};
  outcomes[0].predictions = {{2, {"t2", LabelTrack({0, 0, 1}), LabelTrack({0, 1, 1})}},
                             {0, {"t0", LabelTrack({1, 1}), LabelTrack({1, 1})}}};
  outcomes[1].fold.name = "second";
  outcomes[1].fold.seconds = {{"svm", 2.0}};
  outcomes[1].predictions = {{1, {"t1", LabelTrack({0, 1}), LabelTrack({0, 0})}}};
  CombineFolds(std::move(outcomes), result);
  ASSERT_EQ(result.folds.size(), 2u);
  EXPECT_EQ(result.folds[0].name, "first");
  EXPECT_EQ(result.folds[1].name, "second");
  ASSERT_EQ(result.trials.size(), 3u);
  EXPECT_EQ(result.trials[0].id, "t0");
  EXPECT_EQ(result.trials[1].id, "t1");
  EXPECT_EQ(result.trials[2].id, "t2");
  // The folds' stage times overlap when folds run in parallel: they stay per
  // fold, and result.seconds (wall clock of the caller) is not their sum.
  EXPECT_TRUE(result.seconds.empty());
  EXPECT_EQ(result.folds[0].seconds, (std::map<std::string, double>{{"hmm", 0.5}, {"svm", 1.0}}));
  // Pooled over the 7 frames: 5 correct.
  EXPECT_EQ(result.overall.labelled_frames, 7);
  EXPECT_EQ(result.overall.correct_frames, 5);
  EXPECT_DOUBLE_EQ(result.overall.frame_accuracy, 5.0 / 7.0);
}

TEST(CombineFolds, ClassificationScoresEachFoldAndPools) {
  ClassificationResult result;
  result.vocabulary = LabelVocabulary({"x", "y"});
  std::vector<ClassificationFold> folds(2);
  folds[0].name = "fold 1";
  folds[0].truth = {0, 1};
  folds[0].predicted = {0, 1};
  folds[1].name = "fold 2";
  folds[1].truth = {0, 1, 1};
  folds[1].predicted = {1, 1, kUnlabelled};
  CombineFolds(std::move(folds), result);
  ASSERT_EQ(result.folds.size(), 2u);
  EXPECT_EQ(result.folds[0].scores.correct, 2);
  EXPECT_DOUBLE_EQ(result.folds[1].scores.accuracy, 1.0 / 3.0);
  EXPECT_EQ(result.overall.series, 5);
  EXPECT_EQ(result.overall.correct, 3);
  EXPECT_DOUBLE_EQ(result.overall.accuracy, 0.6);
}

Demonstration Split(std::string id, std::string split) {
  Demonstration d;
  d.id = std::move(id);
  if (!split.empty()) d.metadata["split"] = std::move(split);
  return d;
}

TEST(SplitFold, TrainAndTestInDatasetOrder) {
  const Dataset d(
      "d", {}, {},
      {Split("a", "test"), Split("b", "train"), Split("c", "train"), Split("e", "test")});
  const Fold f = SplitFold(d);
  EXPECT_EQ(f.name, "split");
  EXPECT_EQ(f.train, (std::vector<size_t>{1, 2}));
  EXPECT_EQ(f.test, (std::vector<size_t>{0, 3}));
  APPRENTICE_EXPECT_THROW_WITH(
      SplitFold(Dataset("d", {}, {}, {Split("a", "train"), Split("b", "")})), InvalidArgument,
      "demonstration \"b\": expected metadata \"split\" (train or test), "
      "found none");
  APPRENTICE_EXPECT_THROW_WITH(
      SplitFold(Dataset("d", {}, {}, {Split("a", "train"), Split("b", "dev")})), InvalidArgument,
      "expected split train or test, found \"dev\"");
  APPRENTICE_EXPECT_THROW_WITH(SplitFold(Dataset("d", {}, {}, {Split("a", "train")})),
                               InvalidArgument, "expected training and test series, found 1 and 0");
}

// ProtocolFolds: an unknown or malformed protocol is a usage error
// (InvalidArgument); a known one whose requirement the dataset lacks is an
// input error naming what is missing and the protocols that can split it.
TEST(ProtocolFolds, RefusesWhatTheDatasetCannotSplitNamingWhatCan) {
  const std::vector<std::string> supported = {"louo", "loso", "kfold:K", "split"};
  const Dataset no_subjects("d", {}, {},
                            {Split("a", "train"), Split("b", "test"), Split("c", "test")});
  EXPECT_EQ(ProtocolFolds(no_subjects, "split", supported).size(), 1u);
  EXPECT_EQ(ProtocolFolds(no_subjects, "kfold:3", supported).size(), 3u);
  EXPECT_EQ(ApplicableProtocols(no_subjects, supported),
            (std::vector<std::string>{"kfold:K (K <= 3)", "split"}));
  APPRENTICE_EXPECT_THROW_WITH(
      ProtocolFolds(no_subjects, "louo", supported), InputError,
      "dataset \"d\": protocol louo cannot split this dataset (louo: demonstration \"a\" has no "
      "subject); protocols that can: kfold:K (K <= 3), split");
  APPRENTICE_EXPECT_THROW_WITH(ProtocolFolds(no_subjects, "loso", supported), InputError,
                               "has no trial index");
  APPRENTICE_EXPECT_THROW_WITH(ProtocolFolds(no_subjects, "kfold:4", supported), InputError,
                               "4 folds for 3 demonstrations");
  APPRENTICE_EXPECT_THROW_WITH(ProtocolFolds(no_subjects, "kfold:x", supported), InvalidArgument,
                               "expected kfold:K with an integer K >= 2");
  APPRENTICE_EXPECT_THROW_WITH(ProtocolFolds(no_subjects, "halves", supported), InvalidArgument,
                               "protocol \"halves\": expected one of louo, loso, kfold:K, split");
  const std::vector<std::string> frames = {"louo", "loso"};
  APPRENTICE_EXPECT_THROW_WITH(ProtocolFolds(no_subjects, "split", frames), InvalidArgument,
                               "expected one of louo, loso");
  APPRENTICE_EXPECT_THROW_WITH(ProtocolFolds(no_subjects, "louo", frames), InputError,
                               "; none of louo, loso can either");
  // One subject: louo needs two.
  std::vector<Demonstration> one;
  for (const char* id : {"a", "b"}) {
    Demonstration d = Split(id, "train");
    d.subject = "s1";
    one.push_back(std::move(d));
  }
  APPRENTICE_EXPECT_THROW_WITH(ProtocolFolds(Dataset("d", {}, {}, one), "louo", supported),
                               InputError, "at least two subjects, found 1");
}

// --- folds over the ranks of a distributed run (docs/distributed.md) --------------

TEST(RunFoldsDistributed, EveryRankGetsEveryOutcomeInFoldOrderEachFoldRunOnce) {
  const std::vector<Fold> folds = NumberedFolds(7);
  std::vector<std::string> expected;
  for (const Fold& f : folds) expected.push_back(f.name + " done");
  for (int ranks : {2, 3, 4, 9}) {
    std::atomic<int> runs{0};
    const auto got = OnRanks<std::vector<std::string>>(ranks, [&](Communicator& c) {
      return RunFolds(
          folds, {.threads = 1, .communicator = &c},
          [&](const Fold& f) {
            ++runs;
            return f.name + " done";
          },
          [](const std::string& o) { return "<" + o + ">"; },
          [](std::string_view bytes, const Fold&) {
            return std::string(bytes.substr(1, bytes.size() - 2));
          });
    });
    for (const auto& g : got) EXPECT_EQ(g, expected) << ranks;
    EXPECT_EQ(runs.load(), 7) << ranks;
  }
}

TEST(RunFoldsDistributed, EveryRankThrowsTheErrorOfTheLowestFailingFold) {
  // 7 folds on 3 ranks: blocks [0, 2), [2, 4), [4, 7). Folds 3 (rank 1) and
  // 5 (rank 2) fail: every rank, rank 0 too, reports fold 3, as one process.
  const std::vector<Fold> folds = NumberedFolds(7);
  const auto run = [](const Fold& f) {
    if (f.name == "fold 3" || f.name == "fold 5") throw InvalidArgument(f.name + " failed");
    return 1;
  };
  const auto messages = OnRanks<std::string>(3, [&](Communicator& c) -> std::string {
    try {
      RunFolds(
          folds, {.threads = 2, .communicator = &c}, run, [](int o) { return std::to_string(o); },
          [](std::string_view bytes, const Fold&) { return static_cast<int>(bytes.size()); });
    } catch (const InvalidArgument& e) {
      return e.what();
    }
    return "no error";
  });
  for (const auto& m : messages) EXPECT_EQ(m, "fold 3 failed");
}

TEST(RunFoldsDistributed, BlocksAndBytes) {
  EXPECT_EQ(FoldBlockBegin(7, 0, 3), 0u);
  EXPECT_EQ(FoldBlockBegin(7, 1, 3), 2u);
  EXPECT_EQ(FoldBlockBegin(7, 3, 3), 7u);
  EXPECT_EQ(FoldBlockBegin(2, 1, 4), 0u);  // More ranks than folds: some run none.
  const std::vector<std::string> parts = {"a", "", std::string("x\0y", 3)};
  EXPECT_EQ(UnpackFoldBytes(PackFoldBytes(parts)), parts);
  const std::string packed = PackFoldBytes(parts);
  EXPECT_THROW(UnpackFoldBytes(std::string_view(packed).substr(0, packed.size() - 1)), Error);
}

}  // namespace
}  // namespace apprentice::eval
