// SPDX-License-Identifier: Apache-2.0
// Tests of the feature sets (src/recognition/features.cc) and of the
// segmentation evaluation runner (src/recognition/evaluation.cc) on a tiny
// synthetic dataset generated here: 3 subjects x 2 trials, 3 gestures in a
// fixed cycle, 2 channels whose means separate the gestures under noise.
#include "apprentice/recognition/evaluation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "../test_util.h"
#include "apprentice/core/error.h"
#include "apprentice/demonstrator/random.h"
#include "apprentice/features/steps.h"
#include "apprentice/io/file.h"
#include "apprentice/recognition/features.h"
#include "synthetic_segmentation.h"

namespace apprentice::recognition {
namespace {

// The 76 JIGSAWS channel names of io/importers.h.
std::vector<Channel> JigsawsChannels() {
  std::vector<Channel> out;
  const std::vector<std::string> quantities = {
      "pos_x",     "pos_y",     "pos_z",     "rot_r11",   "rot_r12",      "rot_r13",   "rot_r21",
      "rot_r22",   "rot_r23",   "rot_r31",   "rot_r32",   "rot_r33",      "lin_vel_x", "lin_vel_y",
      "lin_vel_z", "rot_vel_x", "rot_vel_y", "rot_vel_z", "gripper_angle"};
  for (const char* arm : {"master_left", "master_right", "slave_left", "slave_right"}) {
    for (const auto& q : quantities) out.push_back({std::string(arm) + "_" + q, ""});
  }
  return out;
}

size_t CountMatches(const std::string& set) {
  const auto patterns = FeatureSetPatterns(set);
  return features::SelectChannels(JigsawsChannels(), patterns, false).size();
}

TEST(FeatureSets, ChannelCountsOnJigsawsNames) {
  // seed001: positions 3+3, linear velocities 3+3, rotational 3+3, gripper 1+1 (issue 6).
  EXPECT_EQ(CountMatches("seed001"), 20u);
  EXPECT_EQ(CountMatches("slave"), 38u);  // + 2 x 9 rotation-matrix entries.
  EXPECT_EQ(CountMatches("slave+master"), 40u);
  EXPECT_EQ(CountMatches("all"), 76u);
  const auto idx =
      features::SelectChannels(JigsawsChannels(), FeatureSetPatterns("seed001"), false);
  for (auto i : idx)
    EXPECT_THAT(JigsawsChannels()[static_cast<size_t>(i)].name, ::testing::StartsWith("slave_"));
  APPRENTICE_EXPECT_THROW_WITH(FeatureSetPatterns("elbow"), InvalidArgument, "\"elbow\"");
}

TEST(FeatureSets, PipelineSpecFollowsSeed001) {
  const io::Json spec = FeaturePipelineSpec({});
  ASSERT_EQ(spec.size(), 4u);  // select, median, gaussian, scale.
  EXPECT_EQ(spec[1]["median"]["window"], 7);
  EXPECT_EQ(spec[1]["median"]["repeat"], 2);
  EXPECT_EQ(spec[3]["scale"]["type"], "min-max");
  const io::Json dpos = FeaturePipelineSpec({.set = "seed001+dpos", .scaling = "none"});
  ASSERT_EQ(dpos.size(), 4u);  // select, median, gaussian, velocity.
  EXPECT_TRUE(dpos[3].contains("velocity"));
  APPRENTICE_EXPECT_THROW_WITH(FeaturePipelineSpec({.scaling = "max"}), InvalidArgument,
                               "expected min-max, z-score or none");
  APPRENTICE_EXPECT_THROW_WITH(FeaturePipelineSpec({.median_window = 4}), InvalidArgument,
                               "odd window");
}

TEST(FeatureSets, StackContextClampsEdges) {
  FrameMatrix x(4, 1);
  x << 10, 11, 12, 13;
  const FrameMatrix s = StackContext(x, {1, 2});
  ASSERT_EQ(s.cols(), 5);
  // Hand-computed: row t = [x(t), x(t-1), x(t+1), x(t-2), x(t+2)], indices clamped to [0, 3].
  FrameMatrix expected(4, 5);
  expected << 10, 10, 11, 10, 12,  //
      11, 10, 12, 10, 13,          //
      12, 11, 13, 10, 13,          //
      13, 12, 13, 11, 13;
  EXPECT_EQ(s, expected);
}

TEST(FeatureSets, NormaliseTrialCentresAndScalesOnlyTheChosenColumns) {
  FrameMatrix x(4, 3);
  x << 1, 10, 5,  //
      2, 20, 5,   //
      3, 30, 5,   //
      6, 40, 5;
  const FrameMatrix c = NormaliseTrial(x, "center", {0, 2});
  // Hand-computed: column 0 has mean 3, column 2 is constant 5; column 1 is not chosen.
  FrameMatrix expected(4, 3);
  expected << -2, 10, 0,  //
      -1, 20, 0,          //
      0, 30, 0,           //
      3, 40, 0;
  EXPECT_EQ(c, expected);
  const FrameMatrix z = NormaliseTrial(x, "z-score", {0, 1, 2});
  for (Eigen::Index j = 0; j < 3; ++j) EXPECT_NEAR(z.col(j).mean(), 0.0, 1e-12) << j;
  // Column 0: deviations -2, -1, 0, 3, population variance 14/4.
  EXPECT_NEAR(z(3, 0), 3 / std::sqrt(14.0 / 4), 1e-12);
  EXPECT_NEAR(std::sqrt(z.col(1).squaredNorm() / 4), 1.0, 1e-12);
  EXPECT_EQ(z.col(2), Eigen::VectorXd::Zero(4));  // Constant: centred, not divided by 0.
  EXPECT_EQ(NormaliseTrial(x, "none", {0}), x);
  APPRENTICE_EXPECT_THROW_WITH(NormaliseTrial(x, "median", {0}), InvalidArgument,
                               "expected none, center or z-score, found \"median\"");
  APPRENTICE_EXPECT_THROW_WITH(NormaliseTrial(x, "center", {3}), InvalidArgument,
                               "expected a column in [0, 3), found 3");
  APPRENTICE_EXPECT_THROW_WITH(FeaturePipelineSpec({.trial_normalisation = "centre"}),
                               InvalidArgument, "found \"centre\"");
}

// --- the synthetic dataset: synthetic_segmentation.h ------------------------------

TEST(FitFrameFeatures, ScalingLearnsFromTrainingTrialsOnly) {
  const Dataset d = MakeDataset();
  const FeatureOptions f{
      .set = "all", .scaling = "min-max", .median_window = 0, .gaussian_sigma = 0};
  const FrameFeatures a = FitFrameFeatures(d, {0, 1}, f);
  const FrameFeatures b = FitFrameFeatures(d, {0, 1, 4}, f);
  const FrameMatrix xa = a.Apply(d[0]);
  // seed 001 section 4.3: offset = mean of the training sequences' minima, range =
  // mean of maxima - that; computed here by hand from trials 0 and 1.
  const auto& s0 = d[0].primary_stream().frames();
  const auto& s1 = d[1].primary_stream().frames();
  const double lo = (s0.col(0).minCoeff() + s1.col(0).minCoeff()) / 2;
  const double hi = (s0.col(0).maxCoeff() + s1.col(0).maxCoeff()) / 2;
  EXPECT_NEAR(xa(3, 0), (s0(3, 0) - lo) / (hi - lo), 1e-12);
  // Another training set, another scaling: the held-out trial 4 did not shape a.
  EXPECT_NE(b.Apply(d[0])(3, 0), xa(3, 0));
  EXPECT_EQ(a.dimension(), 2);
  EXPECT_EQ(FitFrameFeatures(d, {0}, {.set = "all", .context_offsets = {2}}).dimension(), 6);
}

TEST(FitFrameFeatures, TrialNormalisationGivesZeroMeanColumnsInEveryTrial) {
  const Dataset d = MakeDataset(1.0, false, 5.0);
  const FeatureOptions f{.set = "all",
                         .scaling = "min-max",
                         .median_window = 0,
                         .gaussian_sigma = 0,
                         .context_offsets = {2},
                         .trial_normalisation = "center",
                         .trial_normalisation_channels = {"*_pos_x"}};
  const FrameFeatures a = FitFrameFeatures(d, {0, 1, 2, 3}, f);
  const FrameFeatures plain = FitFrameFeatures(
      d, {0, 1, 2, 3},
      {.set = "all", .scaling = "min-max", .median_window = 0, .gaussian_sigma = 0});
  for (size_t i : {size_t{0}, size_t{5}}) {  // A training and a held-out trial.
    const FrameMatrix x = a.Apply(d[i]);
    const FrameMatrix p = plain.Apply(d[i]);
    ASSERT_EQ(x.cols(), 6);
    EXPECT_NEAR(x.col(0).mean(), 0.0, 1e-12) << i;  // pos_x centred on the trial's own mean.
    // The stacked copies come from the normalised frames: mean ~ 0 up to the clamped edges.
    EXPECT_NEAR(x.col(2).mean(), 0.0, 0.05) << i;
    EXPECT_EQ(x.col(1), p.col(1)) << i;  // pos_y is not chosen: the global scaling only.
    EXPECT_NEAR(x(7, 0), p(7, 0) - p.col(0).mean(), 1e-12) << i;
  }
  // In the JSON of result files and so in the fold's recorded options.
  const io::Json j = FeatureOptionsToJson(f);
  EXPECT_EQ(j.at("trial_normalisation"), "center");
  EXPECT_EQ(j.at("trial_normalisation_channels")[0], "*_pos_x");
  EXPECT_EQ(a.ToJson().at("options").at("trial_normalisation"), "center");
  FeatureOptions bad = f;
  bad.trial_normalisation_channels = {"*_gripper_angle"};
  APPRENTICE_EXPECT_THROW_WITH(FitFrameFeatures(d, {0, 1}, bad), InvalidArgument,
                               "expected patterns matching a feature channel, found "
                               "\"*_gripper_angle\"");
}

// --- the runner --------------------------------------------------------------------

TEST(EvaluateSegmentation, LouoFoldsHoldOutOneSubjectAndNeverTrainOnIt) {
  const Dataset d = MakeDataset(1.0, true);
  const eval::SegmentationResult r = EvaluateSegmentation(d, TinyOptions("svm"));
  ASSERT_EQ(r.folds.size(), 3u);
  std::set<std::string> all_test;
  for (const auto& f : r.folds) {
    std::set<std::string> test(f.test_ids.begin(), f.test_ids.end());
    ASSERT_EQ(test.size(), 2u) << f.name;
    const std::string subject = f.test_ids[0].substr(0, 2);
    for (const auto& id : f.test_ids) EXPECT_EQ(id.substr(0, 2), subject);
    for (const auto& id : f.details.at("train_ids")) {
      const std::string train_id = id.get<std::string>();
      EXPECT_FALSE(test.count(train_id)) << f.name << " trains on its test trial " << train_id;
      EXPECT_NE(train_id.substr(0, 2), subject) << f.name;
    }
    EXPECT_EQ(f.details.at("train_ids").size(), 4u);
    // Every 2nd frame of the 4 training trials, labelled ones only.
    EXPECT_GT(f.details.at("svm_training_frames").get<int64_t>(), 4 * 70);
    all_test.insert(test.begin(), test.end());
  }
  // The trial without labels takes part in no fold; the others are each tested once.
  EXPECT_EQ(all_test.size(), 6u);
  EXPECT_FALSE(all_test.count("S1_unlabelled"));
  ASSERT_EQ(r.trials.size(), 6u);
  EXPECT_EQ(r.trials[0].id, "S1_1");  // Dataset order.
  EXPECT_EQ(r.overall.trials, 6);
  EXPECT_GT(r.overall.frame_accuracy, 0.8);
  EXPECT_LE(r.overall.frame_accuracy, 1.0);
}

TEST(EvaluateSegmentation, SvmHmmBeatsSvmSharesTheCacheAndOnlyItFitsInnerSvms) {
  const Dataset d = MakeDataset();
  OutputCache cache;
  SegmentationEvalOptions o = TinyOptions("svm");
  o.cache = &cache;
  const eval::SegmentationResult svm = EvaluateSegmentation(d, o);
  o.method = "svm-hmm";
  const eval::SegmentationResult hmm = EvaluateSegmentation(d, o);
  for (const auto& f : svm.folds) EXPECT_EQ(f.details.at("cache"), "miss");
  for (const auto& f : hmm.folds) EXPECT_EQ(f.details.at("cache"), "memory");
  // Noise sigma = 1 around means 3 apart (~ 7 % pairwise error per frame): the per-frame SVM errs
  // on isolated frames (over-segmentation); the HMM's durations and grammar remove them.
  EXPECT_GT(hmm.overall.edit_score, svm.overall.edit_score + 0.2);
  EXPECT_GE(hmm.overall.frame_accuracy, svm.overall.frame_accuracy);
  EXPECT_GT(hmm.overall.f1_50, svm.overall.f1_50);
  // Issue 22: only svm-hmm and hhmm-svm decode the inner SVMs' outputs on the
  // training trials, so plain svm must not fit them (the "inner_svms" stage);
  // svm-hmm after svm completes the cached entry and gets what a fresh run gets.
  for (const auto& f : svm.folds) {
    SCOPED_TRACE(f.name);
    EXPECT_TRUE(f.seconds.contains("svm"));
    EXPECT_FALSE(f.seconds.contains("inner_svms"));
    EXPECT_FALSE(f.details.contains("inner_support_vectors"));
  }
  o.cache = nullptr;
  const eval::SegmentationResult fresh = EvaluateSegmentation(d, o);
  ASSERT_EQ(hmm.folds.size(), fresh.folds.size());
  for (size_t f = 0; f < fresh.folds.size(); ++f) {
    SCOPED_TRACE(fresh.folds[f].name);
    const io::Json& a = hmm.folds[f].details;
    const io::Json& b = fresh.folds[f].details;
    EXPECT_EQ(a.at("cache"), "memory");
    EXPECT_EQ(a.at("cache_inner"), "miss");
    EXPECT_FALSE(b.contains("cache_inner"));
    EXPECT_TRUE(fresh.folds[f].seconds.contains("inner_svms"));
    EXPECT_TRUE(hmm.folds[f].seconds.contains("inner_svms"));
    EXPECT_EQ(b.at("inner_support_vectors").size(), 2u);  // 2 training subjects, 2 inner SVMs
    EXPECT_EQ(a.at("inner_support_vectors"), b.at("inner_support_vectors"));
    EXPECT_EQ(a.at("hmm"), b.at("hmm"));
  }
  ASSERT_EQ(hmm.trials.size(), fresh.trials.size());
  for (size_t i = 0; i < fresh.trials.size(); ++i) {
    EXPECT_EQ(hmm.trials[i].predicted, fresh.trials[i].predicted) << fresh.trials[i].id;
  }
  // svm again, now on entries holding the inner SVMs: the same record as before.
  o.method = "svm";
  o.cache = &cache;
  const eval::SegmentationResult again = EvaluateSegmentation(d, o);
  for (size_t f = 0; f < again.folds.size(); ++f) {
    EXPECT_EQ(again.folds[f].details.at("cache"), "memory");
    EXPECT_FALSE(again.folds[f].seconds.contains("inner_svms"));
    EXPECT_FALSE(again.folds[f].details.contains("inner_support_vectors"));
  }
  for (size_t i = 0; i < svm.trials.size(); ++i) {
    EXPECT_EQ(again.trials[i].predicted, svm.trials[i].predicted) << svm.trials[i].id;
  }
}

TEST(EvaluateSegmentation, TrialCentringMissesTheCacheAndUndoesSubjectShifts) {
  // Every subject works 4 units further along (1, -1) than the previous one:
  // under LOUO the held-out subject's frames lie outside the training range,
  // until each trial is centred on its own mean.
  const Dataset d = MakeDataset(1.0, false, 4.0);
  OutputCache cache;
  SegmentationEvalOptions o = TinyOptions("svm");
  o.cache = &cache;
  const eval::SegmentationResult plain = EvaluateSegmentation(d, o);
  o.features.trial_normalisation = "center";
  const eval::SegmentationResult centred = EvaluateSegmentation(d, o);
  ASSERT_EQ(plain.folds.size(), centred.folds.size());
  for (size_t f = 0; f < centred.folds.size(); ++f) {
    // Other features, another cache key: the SVMs are refitted, not reused.
    EXPECT_EQ(centred.folds[f].details.at("cache"), "miss");
    EXPECT_NE(centred.folds[f].details.at("cache_key"), plain.folds[f].details.at("cache_key"));
  }
  EXPECT_EQ(centred.configuration.at("features").at("trial_normalisation"), "center");
  EXPECT_EQ(plain.configuration.at("features").at("trial_normalisation"), "none");
  EXPECT_GT(centred.overall.frame_accuracy, plain.overall.frame_accuracy + 0.2);
  EXPECT_GT(centred.overall.frame_accuracy, 0.8);
}

TEST(EvaluateSegmentation, SameResultForOneAndTwoThreadsAndFromDiskCache) {
  const Dataset d = MakeDataset();
  testing::TempDir dir;
  SegmentationEvalOptions o = TinyOptions("svm-hmm");
  o.hmm = ClassifierHmmOptions{.emission = ClassifierEmissionKind::kConfusion,
                               .duration = {.model = DurationModel::kLeftToRight}};
  const eval::SegmentationResult one = EvaluateSegmentation(d, o);
  o.threads = 2;
  o.cache_dir = dir / "cache";
  const eval::SegmentationResult two = EvaluateSegmentation(d, o);
  const eval::SegmentationResult disk = EvaluateSegmentation(d, o);
  ASSERT_EQ(one.trials.size(), two.trials.size());
  for (size_t i = 0; i < one.trials.size(); ++i) {
    EXPECT_EQ(one.trials[i].predicted, two.trials[i].predicted) << one.trials[i].id;
    EXPECT_EQ(one.trials[i].predicted, disk.trials[i].predicted) << one.trials[i].id;
  }
  EXPECT_EQ(one.overall.frame_accuracy, two.overall.frame_accuracy);
  EXPECT_EQ(one.overall.edit_score, two.overall.edit_score);
  for (const auto& f : disk.folds) EXPECT_EQ(f.details.at("cache"), "disk");
  for (size_t f = 0; f < one.folds.size(); ++f) {
    EXPECT_EQ(one.folds[f].details.at("c"), disk.folds[f].details.at("c"));
  }
}

// The result file's JSON without what may differ between a computed and a
// cached run: timings, where the outputs came from, and provenance.
io::Json WithoutRunDetails(const eval::SegmentationResult& r) {
  io::Json j = eval::ToJson(r);
  j.erase("seconds");
  j.erase("provenance");
  for (io::Json& f : j["folds"]) {
    f.erase("seconds");
    f["details"].erase("cache");
  }
  return j;
}

std::vector<std::filesystem::path> CacheFiles(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".outputs") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(EvaluateSegmentation, DiskCacheIsVersionedCborAndGivesTheSameBytes) {
  const Dataset d = MakeDataset();
  testing::TempDir dir;
  SegmentationEvalOptions o = TinyOptions("svm-hmm");
  const eval::SegmentationResult uncached = EvaluateSegmentation(d, o);
  o.cache_dir = dir / "cache";
  const eval::SegmentationResult first = EvaluateSegmentation(d, o);
  const eval::SegmentationResult cached = EvaluateSegmentation(d, o);
  for (const auto& f : first.folds) EXPECT_EQ(f.details.at("cache"), "miss");
  for (const auto& f : cached.folds) EXPECT_EQ(f.details.at("cache"), "disk");
  // Every decision and probability came back exactly: the decoder's output,
  // the scores and the chosen decoder are the same bytes.
  const std::string expected = io::DumpJson(WithoutRunDetails(uncached));
  EXPECT_EQ(io::DumpJson(WithoutRunDetails(first)), expected);
  EXPECT_EQ(io::DumpJson(WithoutRunDetails(cached)), expected);

  // A CBOR document whose header names the format and its version.
  const std::vector<std::filesystem::path> files = CacheFiles(dir / "cache");
  ASSERT_EQ(files.size(), first.folds.size());
  const std::string bytes = io::ReadBinaryFile(files[0]);
  const io::Json j = io::Json::from_cbor(bytes);
  EXPECT_EQ(j.begin().key(), "format");
  EXPECT_EQ(j.at("format"), "apprentice-fold-outputs");
  EXPECT_EQ(j.at("version"), 2);
  ASSERT_FALSE(j.at("trials").empty());
  const io::Json& t = j.at("trials")[0];
  EXPECT_EQ(t.at("probabilities").size(), t.at("rows").get<size_t>() * t.at("cols").get<size_t>());
}

TEST(EvaluateSegmentation, CorruptOrForeignCacheFilesAreRecomputed) {
  const Dataset d = MakeDataset();
  testing::TempDir dir;
  SegmentationEvalOptions o = TinyOptions("svm");
  o.cache_dir = dir / "cache";
  const eval::SegmentationResult first = EvaluateSegmentation(d, o);
  const std::vector<std::filesystem::path> files = CacheFiles(dir / "cache");
  ASSERT_EQ(files.size(), 3u);  // one per fold
  const std::string good = io::ReadBinaryFile(files[0]);
  // Truncated, garbage, another version, and nested deeper than any valid
  // file (the reader must stop before the stack does).
  io::Json other = io::Json::from_cbor(io::ReadBinaryFile(files[2]));
  other["version"] = 1;
  const std::vector<uint8_t> other_bytes = io::Json::to_cbor(other);
  io::WriteFileAtomically(files[0], good.substr(0, good.size() / 2));
  io::WriteFileAtomically(files[1], std::string("apprentice-fold-outputs 1\n\x01\x02\x03", 29));
  io::WriteFileAtomically(files[2], std::string(other_bytes.begin(), other_bytes.end()));
  const eval::SegmentationResult again = EvaluateSegmentation(d, o);
  for (size_t f = 0; f < 3; ++f) EXPECT_EQ(again.folds[f].details.at("cache"), "miss") << f;
  EXPECT_EQ(io::DumpJson(WithoutRunDetails(again)), io::DumpJson(WithoutRunDetails(first)));
  // Rewritten (the same outputs, new timings): the next run reads them.
  io::Json rewritten = io::Json::from_cbor(io::ReadBinaryFile(files[0]));
  io::Json before = io::Json::from_cbor(good);
  rewritten.erase("seconds");
  before.erase("seconds");
  EXPECT_EQ(rewritten, before);
  const eval::SegmentationResult third = EvaluateSegmentation(d, o);
  for (const auto& f : third.folds) EXPECT_EQ(f.details.at("cache"), "disk");

  // Well-formed, but a trial one frame short, and another with a decision
  // outside the labels: both would make the decoder read past its matrices.
  io::Json short_trial = io::Json::from_cbor(io::ReadBinaryFile(files[2]));
  short_trial["trials"][0]["decisions"].erase(short_trial["trials"][0]["decisions"].size() - 1);
  const std::vector<uint8_t> short_bytes = io::Json::to_cbor(short_trial);
  io::WriteFileAtomically(files[2], std::string(short_bytes.begin(), short_bytes.end()));
  const eval::SegmentationResult shortened = EvaluateSegmentation(d, o);
  EXPECT_EQ(std::count_if(shortened.folds.begin(), shortened.folds.end(),
                          [](const auto& f) { return f.details.at("cache") == "miss"; }),
            1);
  io::Json bad_label = io::Json::from_cbor(io::ReadBinaryFile(files[2]));
  bad_label["trials"][0]["decisions"][0] = 99;
  const std::vector<uint8_t> bad_bytes = io::Json::to_cbor(bad_label);
  io::WriteFileAtomically(files[2], std::string(bad_bytes.begin(), bad_bytes.end()));
  const eval::SegmentationResult relabelled = EvaluateSegmentation(d, o);
  EXPECT_EQ(std::count_if(relabelled.folds.begin(), relabelled.folds.end(),
                          [](const auto& f) { return f.details.at("cache") == "miss"; }),
            1);
  EXPECT_EQ(io::DumpJson(WithoutRunDetails(relabelled)), io::DumpJson(WithoutRunDetails(first)));

  io::WriteFileAtomically(files[0], std::string(1 << 20, '\x81'));    // [[[[...
  std::string huge_array("\x9b\xff\xff\xff\xff\xff\xff\xff\xff", 9);  // 2^64 - 1 elements
  io::WriteFileAtomically(files[1], huge_array);
  const eval::SegmentationResult fourth = EvaluateSegmentation(d, o);
  // The files are named by key, not by fold: two of the folds miss.
  EXPECT_EQ(std::count_if(fourth.folds.begin(), fourth.folds.end(),
                          [](const auto& f) { return f.details.at("cache") == "miss"; }),
            2);
  EXPECT_EQ(io::DumpJson(WithoutRunDetails(fourth)), io::DumpJson(WithoutRunDetails(first)));
}

TEST(EvaluateSegmentation, LosoAndHmmNetwork) {
  const Dataset d = MakeDataset();
  SegmentationEvalOptions o = TinyOptions("hmm-network");
  o.protocol = "loso";
  o.network.max_states = 2;
  o.network.iterations = 5;
  const eval::SegmentationResult r = EvaluateSegmentation(d, o);
  ASSERT_EQ(r.folds.size(), 2u);  // Trial indices 1 and 2.
  for (const auto& f : r.folds) EXPECT_EQ(f.test_ids.size(), 3u);
  EXPECT_GT(r.overall.frame_accuracy, 0.8);
}

// ---------------------------------------------------------------------------
// Decoder selection (SelectClassifierHmm): every candidate scored by its
// held-out groups, recomputed here from ClassifierHmm and ScoreSegmentation.

struct SelectionData {
  std::vector<LabelTrack> truth;
  std::vector<FrameClassifierOutput> outputs;
  std::vector<int32_t> groups;
};

// 6 trials in 3 groups; 3 actions in runs of 15-40 frames; a classifier right
// with probability 0.6-0.9 per frame that otherwise bursts onto a wrong class
// for 1-4 frames (over-segmentation the decoder has to smooth away).
SelectionData MakeSelectionData() {
  SelectionData d;
  demonstrator::Rng rng(11);
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<int32_t> labels;
    for (int run = 0; run < 6; ++run) {
      const int32_t action = (trial + run) % 3;
      const int length = rng.UniformInt(15, 40);
      for (int t = 0; t < length; ++t) labels.push_back(action);
    }
    const auto frames = static_cast<Eigen::Index>(labels.size());
    FrameMatrix p(frames, 3);
    std::vector<int32_t> decisions(labels.size());
    for (Eigen::Index t = 0; t < frames; ++t) {
      int32_t said = labels[static_cast<size_t>(t)];
      if (t > 0 && decisions[static_cast<size_t>(t - 1)] != labels[static_cast<size_t>(t - 1)] &&
          rng.Bernoulli(0.6)) {
        said = decisions[static_cast<size_t>(t - 1)];  // the burst goes on
      } else if (rng.Bernoulli(0.15)) {
        said = (said + rng.UniformInt(1, 2)) % 3;
      }
      const double q = rng.Uniform(0.6, 0.9);
      p.row(t).setConstant((1.0 - q) / 2.0);
      p(t, said) = q;
      decisions[static_cast<size_t>(t)] = said;
    }
    d.truth.emplace_back(std::move(labels));
    d.outputs.push_back({std::move(decisions), std::move(p)});
    d.groups.push_back(trial % 3);
  }
  return d;
}

TEST(SelectClassifierHmm, ScoresEveryCandidateOnHeldOutGroupsAndKeepsTheBest) {
  const SelectionData d = MakeSelectionData();
  const LabelVocabulary vocabulary({"G1", "G2", "G3"});
  DecoderSelectionOptions options;
  options.emission_weights = {0.05, 0.3, 1.0};
  const DecoderSelection s =
      SelectClassifierHmm(d.truth, d.outputs, d.groups, 3, vocabulary, options);
  const io::Json& table = s.table.at("candidates");
  ASSERT_EQ(table.size(), 3u * 2u * 2u);
  EXPECT_EQ(s.table.at("groups"), 3);
  double best = -1.0;
  size_t best_index = 0, index = 0;
  for (double weight : options.emission_weights) {
    for (DecodeRule decode : options.decodes) {
      for (double pc : options.transition_pseudo_counts) {
        SCOPED_TRACE(::testing::Message()
                     << weight << " " << static_cast<int>(decode) << " " << pc);
        ClassifierHmmOptions h = options.base;
        h.emission_weight = weight;
        h.decode = decode;
        h.transition_pseudo_count = pc;
        // Reference: the held-out group g decoded by a decoder fitted on the others.
        std::vector<eval::TrialPrediction> predictions;
        for (int32_t g = 0; g < 3; ++g) {
          std::vector<LabelTrack> truth;
          std::vector<FrameClassifierOutput> outputs;
          for (size_t i = 0; i < d.truth.size(); ++i) {
            if (d.groups[i] != g) {
              truth.push_back(d.truth[i]);
              outputs.push_back(d.outputs[i]);
            }
          }
          const ClassifierHmm hmm = ClassifierHmm::Fit(truth, outputs, 3, h);
          for (size_t i = 0; i < d.truth.size(); ++i) {
            if (d.groups[i] == g) {
              predictions.push_back({std::to_string(i), d.truth[i], hmm.Decode(d.outputs[i])});
            }
          }
        }
        const eval::SegmentationScores ref = eval::ScoreSegmentation(predictions, vocabulary);
        const io::Json& row = table.at(index);
        EXPECT_EQ(row.at("emission_weight").get<double>(), weight);
        EXPECT_EQ(row.at("decode"), decode == DecodeRule::kViterbi ? "viterbi" : "posterior");
        EXPECT_EQ(row.at("transition_pseudo_count").get<double>(), pc);
        EXPECT_DOUBLE_EQ(row.at("frame_accuracy").get<double>(), ref.frame_accuracy);
        EXPECT_DOUBLE_EQ(row.at("edit_score").get<double>(), ref.edit_score);
        const double score = ref.frame_accuracy + ref.edit_score;
        if (score > best) {
          best = score;
          best_index = index;
        }
        ++index;
      }
    }
  }
  const io::Json& winner = table.at(best_index);
  EXPECT_EQ(s.chosen.emission_weight, winner.at("emission_weight").get<double>());
  EXPECT_EQ(s.chosen.transition_pseudo_count, winner.at("transition_pseudo_count").get<double>());
  EXPECT_EQ(s.chosen.decode == DecodeRule::kViterbi ? "viterbi" : "posterior",
            winner.at("decode").get<std::string>());
  EXPECT_EQ(s.table.at("chosen").at("emission_weight"), winner.at("emission_weight"));
  // The base options pass through; the bursts make a smoothing decoder win over
  // the classifier's own labels, which the selection must see: its winner beats
  // the weakest candidate clearly.
  EXPECT_EQ(s.chosen.emission, options.base.emission);
  double worst = 3.0;
  for (const auto& row : table) worst = std::min(worst, row.at("score").get<double>());
  EXPECT_GT(best, worst + 0.05);
}

TEST(SelectClassifierHmm, RejectsMismatchedSizesOneGroupAndNoCandidates) {
  SelectionData d = MakeSelectionData();
  const LabelVocabulary vocabulary({"G1", "G2", "G3"});
  std::vector<int32_t> short_groups(d.groups.begin(), d.groups.end() - 1);
  APPRENTICE_EXPECT_THROW_WITH(SelectClassifierHmm(d.truth, d.outputs, short_groups, 3, vocabulary),
                               InvalidArgument,
                               "expected as many outputs and groups as trials (6), found 6 and 5");
  std::vector<int32_t> one_group(d.groups.size(), 4);
  APPRENTICE_EXPECT_THROW_WITH(SelectClassifierHmm(d.truth, d.outputs, one_group, 3, vocabulary),
                               InvalidArgument, "at least 2 inner groups, found 1");
  DecoderSelectionOptions none;
  none.decodes.clear();
  APPRENTICE_EXPECT_THROW_WITH(
      SelectClassifierHmm(d.truth, d.outputs, d.groups, 3, vocabulary, none), InvalidArgument,
      "at least one emission weight, decode rule and transition pseudo-count");
}

TEST(EvaluateSegmentation, BareSvmHmmSelectsItsDecoderPerFoldAndRecordsIt) {
  const Dataset d = MakeDataset();
  SegmentationEvalOptions o = TinyOptions("svm-hmm");
  const eval::SegmentationResult bare = EvaluateSegmentation(d, o);
  EXPECT_TRUE(bare.configuration.at("hmm").at("best_configuration").get<bool>());
  EXPECT_EQ(bare.configuration.at("hmm").at("selected_per_fold").at("emission_weights").size(),
            o.selection.emission_weights.size());
  for (const auto& f : bare.folds) {
    SCOPED_TRACE(f.name);
    const io::Json& sel = f.details.at("hmm_selection");
    EXPECT_EQ(sel.at("candidates").size(), 7u * 2u * 2u);
    EXPECT_EQ(sel.at("groups"), 2);  // LOUO over 3 subjects: 2 training subjects
    // The decoder fitted for the test trials is the chosen one.
    EXPECT_EQ(f.details.at("hmm").at("emission_weight"), sel.at("chosen").at("emission_weight"));
    EXPECT_EQ(f.details.at("hmm").at("decode"), sel.at("chosen").at("decode"));
    EXPECT_EQ(f.details.at("hmm").at("transition_pseudo_count"),
              sel.at("chosen").at("transition_pseudo_count"));
  }
  // The selection runs inside each fold: the same choices and labels at 2 threads.
  o.threads = 2;
  const eval::SegmentationResult two = EvaluateSegmentation(d, o);
  for (size_t f = 0; f < bare.folds.size(); ++f) {
    EXPECT_EQ(bare.folds[f].details.at("hmm_selection"), two.folds[f].details.at("hmm_selection"));
  }
  for (size_t i = 0; i < bare.trials.size(); ++i) {
    EXPECT_EQ(bare.trials[i].predicted, two.trials[i].predicted) << bare.trials[i].id;
  }
  o.threads = 1;
  // A fixed decoder skips the selection.
  o.hmm = DefaultClassifierHmmOptions();
  const eval::SegmentationResult fixed = EvaluateSegmentation(d, o);
  EXPECT_FALSE(fixed.configuration.at("hmm").at("best_configuration").get<bool>());
  EXPECT_EQ(fixed.configuration.at("hmm").at("decode"), "viterbi");
  for (const auto& f : fixed.folds) EXPECT_FALSE(f.details.contains("hmm_selection"));
}

TEST(EvaluateSegmentation, RejectsBadOptions) {
  const Dataset d = MakeDataset();
  APPRENTICE_EXPECT_THROW_WITH(
      EvaluateSegmentation(d, TinyOptions("crf")), InvalidArgument,
      "expected one of svm, svm-hmm, hmm-network, gmm-hmm-network, hhmm, hhmm-svm, found \"crf\"");
  SegmentationEvalOptions o = TinyOptions("svm");
  o.level = "operation";
  EXPECT_THROW(EvaluateSegmentation(d, o), InvalidArgument);
  o = TinyOptions("svm");
  o.subsample = 0;
  APPRENTICE_EXPECT_THROW_WITH(EvaluateSegmentation(d, o), InvalidArgument, "subsample");
  o = TinyOptions("svm");
  o.protocol = "kfold:1";
  EXPECT_THROW(EvaluateSegmentation(d, o), InvalidArgument);
  APPRENTICE_EXPECT_THROW_WITH(ParseDuration("left-right:0"), InvalidArgument, "left-right:N");
  EXPECT_EQ(ParseDuration("left-right:5").states_per_action, 5);
  EXPECT_EQ(ParseDuration("geometric").model, DurationModel::kGeometric);
  APPRENTICE_EXPECT_THROW_WITH(ParseEmissionKind("posterior"), InvalidArgument,
                               "confusion or scaled");
  EXPECT_EQ(ParseDecodeRule("posterior"), DecodeRule::kPosterior);
  EXPECT_EQ(ParseDecodeRule("viterbi"), DecodeRule::kViterbi);
  APPRENTICE_EXPECT_THROW_WITH(ParseDecodeRule("mpm"), InvalidArgument,
                               "decode: expected viterbi or posterior, found \"mpm\"");
}

}  // namespace
}  // namespace apprentice::recognition
