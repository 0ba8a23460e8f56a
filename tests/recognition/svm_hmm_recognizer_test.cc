// SPDX-License-Identifier: Apache-2.0
// Tests of the saved seed-001 recogniser (src/recognition/svm_hmm_recognizer.cc):
// a fit on an eval fold's training trials is that fold's model, the model file
// round-trips bit for bit and refuses malformed files with located errors, and
// the streaming decoder equals the batch decoder within its lag.
#include "apprentice/recognition/svm_hmm_recognizer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "../test_util.h"
#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "apprentice/recognition/evaluation.h"
#include "apprentice/recognition/svm_hmm_input_stream.h"
#include "synthetic_segmentation.h"

namespace apprentice::recognition {
namespace {

using testing::InvalidArgumentMessage;
using testing::MessageOf;
using testing::TempDir;

SvmHmmOptions FitOptionsOf(const SegmentationEvalOptions& e) {
  return {.level = e.level,
          .features = e.features,
          .subsample = e.subsample,
          .grid = e.grid,
          .hmm = e.hmm,
          .selection = e.selection,
          .seed = e.seed};
}

std::vector<size_t> TrainingIndices(const Dataset& d, const std::vector<std::string>& test) {
  const std::set<std::string> held_out(test.begin(), test.end());
  std::vector<size_t> train;
  for (size_t i = 0; i < d.size(); ++i) {
    if (!held_out.contains(d[i].id)) train.push_back(i);
  }
  return train;
}

size_t IndexOf(const Dataset& d, const std::string& id) {
  for (size_t i = 0; i < d.size(); ++i) {
    if (d[i].id == id) return i;
  }
  ADD_FAILURE() << "no demonstration " << id;
  return 0;
}

TEST(SvmHmmRecognizer, FitOnAFoldsTrainingTrialsIsThatEvalFoldBitForBit) {
  const Dataset d = MakeDataset(1.5);
  for (const bool fixed : {false, true}) {
    SCOPED_TRACE(fixed ? "fixed decoder" : "selected decoder");
    SegmentationEvalOptions e = TinyOptions("svm-hmm");
    if (fixed) e.hmm = DefaultClassifierHmmOptions();
    const eval::SegmentationResult result = EvaluateSegmentation(d, e);
    ASSERT_EQ(result.folds.size(), 3u);
    const eval::SegmentationFold& fold = result.folds[0];
    const SvmHmmRecognizer r =
        FitSvmHmmRecognizer(d, TrainingIndices(d, fold.test_ids), FitOptionsOf(e));
    for (const char* key : {"c", "gamma", "support_vectors", "inner_support_vectors", "grid", "hmm",
                            "svm_training_frames", "training_subjects", "features"}) {
      EXPECT_EQ(r.details().at(key), fold.details.at(key)) << key;
    }
    EXPECT_EQ(r.details().contains("hmm_selection"), !fixed);
    if (!fixed) {
      EXPECT_EQ(r.details().at("hmm_selection"), fold.details.at("hmm_selection"));
    }
    for (const auto& trial : result.trials) {
      if (std::find(fold.test_ids.begin(), fold.test_ids.end(), trial.id) == fold.test_ids.end()) {
        continue;
      }
      EXPECT_EQ(r.Recognize(d[IndexOf(d, trial.id)]).labels, trial.predicted) << trial.id;
    }
  }
}

TEST(SvmHmmRecognizer, FeatureLevelFitEqualsTheDatasetFit) {
  const Dataset d = MakeDataset(1.5);
  const SvmHmmOptions options = FitOptionsOf(TinyOptions("svm-hmm"));
  const std::vector<size_t> train = {0, 1, 2, 3};
  const SvmHmmRecognizer r = FitSvmHmmRecognizer(d, train, options);
  SvmHmmTrainingTrials trials;
  for (size_t i : train) {
    trials.features.push_back(r.features()->Apply(d[i]));
    trials.truth.push_back(*d[i].FindLabels("gesture"));
    trials.groups.push_back(d[i].subject);
  }
  const SvmHmmRecognizer f = FitSvmHmmRecognizer(trials, d.vocabulary("gesture"), options);
  EXPECT_EQ(f.features(), nullptr);
  for (size_t i = 4; i < d.size(); ++i) {
    const FrameMatrix x = r.features()->Apply(d[i]);
    const SvmHmmRecognition a = r.Recognize(d[i], true);
    const SvmHmmRecognition b = f.RecognizeFeatures(ConstFramesView(x.data(), x.rows(), x.cols()));
    EXPECT_EQ(a.labels, b.labels);
    EXPECT_EQ(a.svm.decisions, b.svm.decisions);
    EXPECT_TRUE(a.svm.probabilities == b.svm.probabilities);
    ASSERT_EQ(a.posteriors.rows(), x.rows());
    EXPECT_NEAR(a.posteriors.row(0).sum(), 1.0, 1e-9);
    EXPECT_EQ(b.posteriors.size(), 0);
  }
  EXPECT_THAT(InvalidArgumentMessage([&] { f.Recognize(d[0]); }),
              ::testing::HasSubstr("feature frames"));
  // Too few trials, a wrong label count.
  SvmHmmTrainingTrials one = trials;
  one.features.resize(1);
  one.truth.resize(1);
  one.groups.resize(1);
  EXPECT_THROW(FitSvmHmmRecognizer(one, d.vocabulary("gesture"), options), InvalidArgument);
  SvmHmmTrainingTrials bad = trials;
  bad.truth[1] = LabelTrack(std::vector<int32_t>{0, 1});
  EXPECT_THROW(FitSvmHmmRecognizer(bad, d.vocabulary("gesture"), options), InvalidArgument);
}

TEST(SvmHmmRecognizer, ModelFileRoundTripsBitForBitWithTheSameBytes) {
  const Dataset d = MakeDataset(1.5);
  const SvmHmmRecognizer r =
      FitSvmHmmRecognizer(d, {0, 1, 2, 3}, FitOptionsOf(TinyOptions("svm-hmm")));
  const TempDir dir;
  const Provenance provenance = CurrentProvenance("test", 0, 1, 1);
  WriteSvmHmmRecognizer(dir / "a.json", r, provenance);
  const SvmHmmRecognizerFile file = ReadSvmHmmRecognizer(dir / "a.json");
  EXPECT_EQ(file.header.kind, "svm-hmm-recognizer");
  WriteSvmHmmRecognizer(dir / "b.json", file.recognizer, file.header.provenance);
  EXPECT_EQ(io::ReadInputFile(dir / "a.json"), io::ReadInputFile(dir / "b.json"));
  for (size_t i = 4; i < d.size(); ++i) {
    const SvmHmmRecognition a = r.Recognize(d[i], true);
    const SvmHmmRecognition b = file.recognizer.Recognize(d[i], true);
    EXPECT_EQ(a.labels, b.labels);
    EXPECT_TRUE(a.svm.probabilities == b.svm.probabilities);
    EXPECT_TRUE(a.posteriors == b.posteriors);
  }
  EXPECT_EQ(file.recognizer.hmm().Describe(), r.hmm().Describe());
  const io::Json description = SvmHmmRecognizerDescription(dir / "a.json", file);
  EXPECT_EQ(description.at("labels"), io::Json({"G1", "G2", "G3"}));
  EXPECT_EQ(description.at("dimension"), 2);
}

// A valid file's JSON with one member replaced (a JSON Pointer) or removed.
std::string Mutated(const io::Json& valid, const std::string& pointer,
                    const std::optional<io::Json>& value) {
  io::Json j = valid;
  const io::Json::json_pointer p(pointer);
  if (value) {
    j[p] = *value;
  } else {
    j[p.parent_pointer()].erase(p.back());
  }
  return io::DumpJson(j);
}

TEST(SvmHmmRecognizer, MalformedFilesAreLocatedInputErrors) {
  const Dataset d = MakeDataset(1.5);
  SvmHmmOptions options = FitOptionsOf(TinyOptions("svm-hmm"));
  options.hmm = DefaultClassifierHmmOptions();
  const SvmHmmRecognizer r = FitSvmHmmRecognizer(d, {0, 1, 2, 3}, options);
  const io::Json valid = SvmHmmRecognizerToJson(r, CurrentProvenance("", 0, 1, 1));
  struct Case {
    std::string pointer;
    std::optional<io::Json> value;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"/kind", "hmm", "/kind"},
      {"/version", 2, "/version"},
      {"/extra", 1, "extra"},
      {"/labels", io::Json({"G1", "G1", "G3"}), "/labels"},
      {"/labels", io::Json({"G1", "G2"}), "labels (2)"},
      {"/level", "", "/level"},
      {"/hmm/emission", "neural", "/hmm/emission"},
      {"/hmm/transitions/0/1", 0.9, "/hmm"},
      {"/hmm/initial", io::Json({1.0}), "/hmm/initial"},
      {"/hmm/actions/0/states", 0, "/hmm/actions/0/states"},
      {"/hmm/actions/1/states", 5000, "/hmm/actions/1/states"},
      {"/hmm/actions/2/self_loop", 1.0, "/hmm"},
      {"/hmm/priors/0", -1.0, "/hmm"},
      {"/hmm/confusion", io::Json({{1.0, 0, 0}, {0, 1.0, 0}, {0, 0, 1.0}}), "/hmm/confusion"},
      {"/hmm/emission_weight", 0, "/hmm"},
      {"/features/options/context_offsets", io::Json::array({0}),
       "/features/options/context_offsets/0"},
      {"/features/options/trial_normalisation", "whiten", "/features/options/trial_normalisation"},
      {"/features/options/context_offsets", io::Json::array({1}), "dimension"},
      {"/fit", 3, "/fit"},
      {"/svm", std::nullopt, "svm"},
      {"/hmm/actions", io::Json::array(), "/hmm/actions"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.pointer);
    const std::string text = Mutated(valid, c.pointer, c.value);
    const std::string message =
        MessageOf<InputError>([&] { ParseSvmHmmRecognizer(text, "r.json"); });
    EXPECT_THAT(message, ::testing::HasSubstr("r.json"));
    EXPECT_THAT(message, ::testing::HasSubstr(c.message));
  }
  EXPECT_THROW(ParseSvmHmmRecognizer("{", "r.json"), InputError);
  EXPECT_THROW(ParseSvmHmmRecognizer("[]", "r.json"), InputError);
}

// The fuzz target's seed stays a valid file that round-trips to the same text.
TEST(SvmHmmRecognizer, FuzzSeedParsesAndRoundTrips) {
  const std::string path =
      testing::SourceDir() + "/tests/fuzz/corpus/svm_hmm_recognizer/tiny_confusion.json";
  const SvmHmmRecognizerFile file = ReadSvmHmmRecognizer(path);
  EXPECT_EQ(file.recognizer.hmm().options().emission, ClassifierEmissionKind::kConfusion);
  const std::string text =
      io::DumpJson(SvmHmmRecognizerToJson(file.recognizer, file.header.provenance));
  const SvmHmmRecognizerFile again = ParseSvmHmmRecognizer(text, "again.json");
  EXPECT_EQ(io::DumpJson(SvmHmmRecognizerToJson(again.recognizer, again.header.provenance)), text);
  const FrameMatrix x = FrameMatrix::Zero(3, file.recognizer.dimension());
  EXPECT_EQ(
      file.recognizer.RecognizeFeatures(ConstFramesView(x.data(), 3, x.cols())).labels.num_frames(),
      3);
}

TEST(SvmHmmStream, LagAtLeastTheTrialIsTheBatchViterbiAndShorterLagsDecideOnTime) {
  const Dataset d = MakeDataset(1.5);
  SvmHmmOptions options = FitOptionsOf(TinyOptions("svm-hmm"));
  options.hmm = DefaultClassifierHmmOptions();
  const SvmHmmRecognizer r = FitSvmHmmRecognizer(d, {0, 1, 2, 3}, options);
  const FrameMatrix x = r.features()->Apply(d[5]);
  const LabelTrack batch = r.Recognize(d[5]).labels;
  const Eigen::Index t_count = x.rows();
  for (const int64_t lag : {int64_t{t_count}, int64_t{t_count + 10}, int64_t{20}, int64_t{0}}) {
    SCOPED_TRACE(lag);
    SvmHmmStream stream(r, lag);
    std::vector<int32_t> labels;
    for (Eigen::Index t = 0; t < t_count; ++t) {
      const Eigen::VectorXd row = x.row(t).transpose();
      const std::optional<int32_t> decided = stream.Push(std::span(row.data(), row.size()));
      EXPECT_EQ(decided.has_value(), t >= lag);
      if (decided) labels.push_back(*decided);
    }
    const std::vector<int32_t> rest = stream.Finish();
    EXPECT_EQ(static_cast<int64_t>(rest.size()), std::min<int64_t>(lag, t_count));
    labels.insert(labels.end(), rest.begin(), rest.end());
    ASSERT_EQ(static_cast<Eigen::Index>(labels.size()), t_count);
    if (lag >= t_count) {
      EXPECT_EQ(LabelTrack(labels), batch);
    } else {
      // A decision made with `lag` frames of look-ahead: the batch path's label
      // on most frames (measured: all but a few near label changes).
      int64_t same = 0;
      for (Eigen::Index t = 0; t < t_count; ++t) same += labels[t] == batch[t] ? 1 : 0;
      EXPECT_GT(same, t_count * 8 / 10);
    }
    EXPECT_EQ(stream.frames(), 0);
  }
  SvmHmmStream stream(r, 5);
  const std::vector<double> wrong = {1.0};
  EXPECT_THROW(stream.Push(wrong), InvalidArgument);
  const std::vector<double> nan = {NAN, 0.0};
  EXPECT_THROW(stream.Push(nan), InvalidArgument);
  EXPECT_EQ(stream.frames(), 0);
  EXPECT_THROW(SvmHmmStream(r, -1), InvalidArgument);
}

// Raw frames through the streamed pipeline (a Gaussian filter: latency > 0) and
// the context stacking: with lag >= the recording, Recognize's labels exactly.
TEST(SvmHmmInputStream, RawFramesGiveTheBatchLabelsWithALongLag) {
  const Dataset d = MakeDataset(1.5);
  SvmHmmOptions options = FitOptionsOf(TinyOptions("svm-hmm"));
  options.features.gaussian_sigma = 1.0;
  options.features.context_offsets = {2, 5};
  options.hmm = DefaultClassifierHmmOptions();
  const SvmHmmRecognizer r = FitSvmHmmRecognizer(d, {0, 1, 2, 3}, options);
  const TimeSeries& series = d[4].primary_stream();
  const LabelTrack batch = r.Recognize(d[4]).labels;
  const int64_t t_count = series.num_frames();
  for (const int64_t lag : {t_count, int64_t{0}}) {
    SCOPED_TRACE(lag);
    SvmHmmInputStream stream(r, lag, series.rate_hz());
    EXPECT_GE(stream.latency(), 5 + lag);
    std::vector<int32_t> labels;
    for (int64_t t = 0; t < t_count; ++t) {
      const Eigen::VectorXd row = series.frames().row(t).transpose();
      const std::vector<int32_t> got =
          stream.Push(series.Time(t), std::span(row.data(), static_cast<size_t>(row.size())));
      labels.insert(labels.end(), got.begin(), got.end());
      EXPECT_LE(static_cast<int64_t>(labels.size()), t + 1);
    }
    // A bad frame is refused and changes nothing.
    const std::vector<double> nan = {NAN, 0.0};
    EXPECT_THROW(stream.Push(1e9, nan), InvalidArgument);
    const std::vector<double> late = {0.0, 0.0};
    EXPECT_THROW(stream.Push(series.Time(0), late), InvalidArgument);
    const std::vector<int32_t> rest = stream.Finish();
    labels.insert(labels.end(), rest.begin(), rest.end());
    ASSERT_EQ(static_cast<int64_t>(labels.size()), t_count);
    if (lag >= t_count) {
      EXPECT_EQ(LabelTrack(labels), batch);
    }
  }
  SvmHmmOptions normalised = FitOptionsOf(TinyOptions("svm-hmm"));
  normalised.features.trial_normalisation = "center";
  const SvmHmmRecognizer n = FitSvmHmmRecognizer(d, {0, 1, 2, 3}, normalised);
  EXPECT_THAT(InvalidArgumentMessage([&] { SvmHmmInputStream(n, 5); }),
              ::testing::HasSubstr("needs the whole trial"));
}

}  // namespace
}  // namespace apprentice::recognition
