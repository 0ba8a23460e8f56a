// SPDX-License-Identifier: Apache-2.0
// Whole pipelines: the seed 001 section 4.3 chain against numpy/scipy, fitting over
// many sequences, the fitted-pipeline JSON and file, and the streaming
// pipeline against the batch one (bit for bit) on seeded random data.

#include "apprentice/features/pipeline.h"
#include "signal/signal_test_util.h"
#include "test_util.h"
#include "thread_communicator.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/io/file.h"
#include "apprentice/train/sharding.h"

namespace apprentice::features {
namespace {

using signal::testing::ExpectIdentical;
using signal::testing::Matches;
using signal::testing::RandomFrames;
using signal::testing::ReadFixture;
using ::testing::HasSubstr;

Pipeline Spec(const std::string& text) {
  const io::JsonDocument doc = io::ParseJson(text, "p.json");
  return Pipeline::FromSpec(doc.root());
}

Pipeline RoundTrip(const Pipeline& p) {
  const io::JsonDocument doc(PipelineToJson(p), "fitted.json");
  return PipelineFromJson(doc.root());
}

const char* const kSeed001 = R"([{"median": {"window": 7, "repeat": 2}},
                                 {"gaussian": {"sigma": 2}},
                                 {"velocity": {"append": true}},
                                 {"scale": {"type": "min-max"}}])";

TimeSeries ChainInput(int i) {
  const FrameMatrix raw = ReadFixture("chain" + std::to_string(i) + "_input.csv");
  std::vector<double> t(static_cast<size_t>(raw.rows()));
  for (Eigen::Index r = 0; r < raw.rows(); ++r) t[static_cast<size_t>(r)] = raw(r, 0);
  return TimeSeries::WithTimestamps(raw.rightCols(3), {{"x", "m"}, {"y", "m"}, {"z", "m"}}, t);
}

// The reference fixtures of this module (tests/reference/make_pipeline_fixtures.py).
FrameMatrix PipelineFixture(const std::string& name) {
  return ReadFixture("../../features/reference/" + name);
}

TimeSeries Random(Eigen::Index n, Eigen::Index channels, unsigned seed, bool with_rate) {
  std::vector<Channel> names;
  for (Eigen::Index c = 0; c < channels; ++c) {
    names.push_back(
        {(c % 2 == 0 ? "bend_" : "press_") + std::to_string(c), c % 2 == 0 ? "deg" : "N"});
  }
  FrameMatrix x = RandomFrames(n, channels, seed);
  if (with_rate) return TimeSeries::WithRate(std::move(x), names, 100.0);
  std::mt19937_64 rng(seed + 7);
  std::uniform_real_distribution<double> u(0.002, 0.02);
  std::vector<double> t(static_cast<size_t>(n));
  double now = 0.0;
  for (auto& v : t) v = (now += u(rng));
  return TimeSeries::WithTimestamps(std::move(x), names, t);
}

// seed 001 section 4.3 on the fixture of tests/reference/make_signal_fixtures.py:
// min-max(hstack(g, numpy.gradient(g, t, axis=0))), g = gaussian_filter1d(
// median_filter(median_filter(x, (7, 1)), (7, 1)), 2.0), fitted on both sequences.
TEST(FeaturesPipeline, Seed001ChainMatchesScipy) {
  const std::vector<TimeSeries> demos = {ChainInput(0), ChainInput(1)};
  Pipeline p = Spec(kSeed001);
  p.Fit(demos);
  ASSERT_TRUE(p.fitted());
  ASSERT_EQ(p.output_channels().size(), 6u);
  EXPECT_EQ(p.output_channels()[3], (Channel{"x_velocity", "m/s"}));
  for (int i = 0; i < 2; ++i) {
    const TimeSeries y = p.Apply(demos[static_cast<size_t>(i)]);
    EXPECT_TRUE(Matches(y.frames(), ReadFixture("chain" + std::to_string(i) + "_output.csv")))
        << "demo " << i;
    EXPECT_EQ(y.timestamps(), demos[static_cast<size_t>(i)].timestamps());
  }
  // Streaming gives the same frames exactly; latency 6 + 8 + 1 frames.
  EXPECT_EQ(p.latency(), 15);
  for (const auto& demo : demos) {
    StreamingPipeline s(p);
    FrameMatrix out(demo.num_frames(), 6);
    Eigen::Index n = 0;
    for (int64_t t = 0; t < demo.num_frames(); ++t) {
      const auto r = demo.frames().row(t);
      const StreamOutput o = s.Push(demo.Time(t), {r.data(), 3});
      for (Eigen::Index k = 0; k < o.size(); ++k) out.row(n++) = o.frames.row(k);
      EXPECT_EQ(n, std::max<Eigen::Index>(0, t + 1 - 15));
    }
    const StreamOutput o = s.Finish();
    for (Eigen::Index k = 0; k < o.size(); ++k) out.row(n++) = o.frames.row(k);
    ASSERT_EQ(n, demo.num_frames());
    ExpectIdentical(out, p.Apply(demo).frames(), "seed 001 streaming");
  }
}

// The seed's full description also smooths the velocity again and scales per
// modality; fixture from tests/reference/make_pipeline_fixtures.py.
TEST(FeaturesPipeline, SmoothedVelocityChainMatchesScipy) {
  const std::vector<TimeSeries> demos = {ChainInput(0), ChainInput(1)};
  Pipeline p = Spec(R"([{"median": {"window": 7, "repeat": 2}},
                        {"gaussian": {"sigma": 2}},
                        {"velocity": {"append": true}},
                        {"gaussian": {"sigma": 1.5, "channels": ["*_velocity"]}},
                        {"scale": {"type": "z-score", "channels": ["*_velocity"]}},
                        {"scale": {"type": "min-max", "channels": ["x", "y", "z"]}}])");
  p.Fit(demos);
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(Matches(p.Apply(demos[static_cast<size_t>(i)]).frames(),
                        PipelineFixture("smoothed_chain" + std::to_string(i) + "_output.csv")))
        << "demo " << i;
  }
}

TEST(FeaturesPipeline, FitReadsEachSequenceOncePerLearningStepWithoutConcatenating) {
  std::vector<TimeSeries> demos;
  for (unsigned s = 0; s < 4; ++s) demos.push_back(Random(30 + s, 2, s, true));
  Pipeline p = Spec(
      R"([{"median": {"window": 3}}, {"scale": {}}, {"velocity": {}}, {"scale": {"type": "z-score"}}])");
  std::vector<int> calls(demos.size(), 0);
  p.Fit(demos.front().channels(), demos.size(), [&](size_t i) {
    ++calls[i];
    return demos[i];
  });
  EXPECT_EQ(calls, (std::vector<int>{2, 2, 2, 2}));
  // The second scaler saw the output of the first three steps: z-scores pooled
  // over the training sequences have mean 0 (numpy.mean of the stacked frames).
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(2);
  double frames = 0;
  for (const auto& d : demos) {
    const TimeSeries y = p.Apply(d);
    sum += y.frames().colwise().sum().transpose();
    frames += static_cast<double>(y.num_frames());
  }
  EXPECT_NEAR(sum(0) / frames, 0.0, 1e-12);
  EXPECT_NEAR(sum(1) / frames, 0.0, 1e-12);
}

TEST(FeaturesPipeline, FitErrors) {
  Pipeline p = Spec(R"([{"scale": {}}])");
  const std::vector<Channel> ch = {{"a", ""}};
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                p.Fit(ch, 0, [](size_t) -> TimeSeries { throw std::logic_error("unused"); });
              }),
              HasSubstr("step scale (p.json:/0): learns from data, expected at least one training "
                        "sequence"));
  const TimeSeries other = Random(5, 2, 1, true);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage(
                  [&] { p.Fit(ch, 1, [&](size_t) { return other; }); }),
              HasSubstr("sequence 0: channels [bend_0, press_1], expected [a]"));
  // A sequence too short for a step names the sequence and the step.
  Pipeline q = Spec(R"([{"velocity": {}}, {"scale": {}}])");
  const TimeSeries one = Random(1, 1, 2, true);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                q.Fit({&one, 1});
              }),
              HasSubstr("sequence 0: step velocity (p.json:/0): "));
  EXPECT_FALSE(q.fitted());
  // An unfitted pipeline is refused by Apply, the streaming form and ToJson.
  const TimeSeries two = Random(2, 1, 3, true);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { q.Apply(two); }),
              HasSubstr("expected a fitted pipeline"));
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { StreamingPipeline s(q); }),
              HasSubstr("expected a fitted pipeline"));
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { PipelineToJson(q); }),
              HasSubstr("expected a fitted pipeline"));
}

// A distributed fit (docs/distributed.md): the learning steps' per-chunk
// sums are merged in chunk order, so 1 to 5 ranks (threads here), each asked
// only for the sequences of its chunks, give the pipeline of one process bit
// for bit; 70 sequences make chunks of one and two sequences.
TEST(FeaturesPipeline, DistributedFitIsTheSameForAnyNumberOfRanks) {
  std::vector<TimeSeries> demos;
  for (unsigned s = 0; s < 70; ++s) demos.push_back(Random(9 + s % 7, 3, 40 + s, true));
  const std::string spec =
      R"([{"scale": {"type": "z-score"}}, {"pca": {"components": 2}}, {"velocity": {}},
          {"scale": {}}])";
  Pipeline alone = Spec(spec);
  alone.Fit(demos);
  const std::string expected = PipelineToJson(alone).dump();
  for (int ranks = 1; ranks <= 5; ++ranks) {
    const auto fitted = OnRanks<std::string>(ranks, [&](Communicator& c) {
      const train::Shard shard = train::ShardOf(demos.size(), c.rank(), c.size());
      Pipeline p = Spec(spec);
      p.Fit(demos.front().channels(), demos.size(),
            [&](size_t i) {
              if (i < shard.begin || i >= shard.end) throw std::logic_error("not this rank's");
              return demos[i];
            },
            {.communicator = &c});
      return PipelineToJson(p).dump();
    });
    for (int r = 0; r < ranks; ++r) {
      EXPECT_EQ(fitted[static_cast<size_t>(r)], expected) << ranks << " ranks, rank " << r;
    }
  }
  // A sequence a step cannot fit is every rank's error: the first one's, as
  // one process reports it.
  for (const auto& [i, t, c] : {std::tuple{50, 2, 1}, std::tuple{60, 1, 0}}) {
    FrameMatrix f = demos[i].frames();
    f(t, c) = std::nan("");
    demos[i] = TimeSeries::WithRate(std::move(f), demos[i].channels(), 100.0);
  }
  Pipeline p = Spec(R"([{"pca": {"components": 2}}])");
  const std::string one = apprentice::testing::InvalidArgumentMessage([&] { p.Fit(demos); });
  EXPECT_THAT(one, HasSubstr("sequence 50 frame 2 channel 1"));
  const auto messages = OnRanks<std::string>(3, [&](Communicator& c) {
    Pipeline q = Spec(R"([{"pca": {"components": 2}}])");
    return apprentice::testing::InvalidArgumentMessage([&] {
      q.Fit(demos.front().channels(), demos.size(), [&](size_t i) { return demos[i]; },
            {.communicator = &c});
    });
  });
  EXPECT_EQ(messages, (std::vector<std::string>{one, one, one}));
}

// Issue 15: a window longer than the longest sequence is refused at its
// pointer before anything is allocated; shorter sequences are still padded.
TEST(FeaturesPipeline, WindowsAreCheckedAgainstTheLongestSequence) {
  const std::vector<TimeSeries> train = {Random(20, 2, 1, true), Random(30, 2, 2, true)};
  auto refused = [&](const std::string& text) {
    Pipeline p = Spec(text);
    return testing::MessageOf<InputError>([&] { p.Fit(train); });
  };
  EXPECT_THAT(refused(R"([{"median": {"window": 31}}])"),
              HasSubstr("p.json:/0/median/window: step median: expected a window of at most 30 "
                        "frames (the longest demonstration it is fitted on), found one of 31 "
                        "frames"));
  EXPECT_THAT(refused(R"([{"gaussian": {"sigma": 1, "radius": 15}}])"),
              HasSubstr("p.json:/0/gaussian/radius: step gaussian: expected a window of at most "
                        "30 frames (the longest demonstration it is fitted on), found one of 31 "
                        "frames (2 * radius + 1)"));
  EXPECT_THAT(refused(R"([{"gaussian": {"sigma": 4}}])"),
              HasSubstr("p.json:/0/gaussian/sigma: step gaussian: expected a window of at most 30 "
                        "frames (the longest demonstration it is fitted on), found one of 33 "
                        "frames (2 * truncate * sigma + 1)"));
  EXPECT_THAT(refused(R"([{"savgol": {"window": 31, "polyorder": 2}}])"),
              HasSubstr("p.json:/0/savgol/window"));
  // The length at a step's input follows the steps before it.
  EXPECT_THAT(
      refused(R"([{"normalize_length": {"frames": 4}}, {"moving_average": {"window": 5}}])"),
      HasSubstr("p.json:/1/moving_average/window: step moving_average: expected a window "
                "of at most 4 frames"));
  EXPECT_THAT(refused(R"([{"resample": {"rate_hz": 1e12}}])"),
              HasSubstr("p.json:/0/resample/rate_hz: step resample: expected at most 2147483647 "
                        "output frames"));
  EXPECT_THAT(refused(R"([{"downsample": {"factor": 2}}, {"median": {"window": 17}}])"),
              HasSubstr("p.json:/1/median/window: step median: expected a window of at most 15 "
                        "frames"));

  // A window of the longest sequence fits, and the shorter one is extended by the edge mode.
  Pipeline p = Spec(R"([{"median": {"window": 29}}])");
  p.Fit(train);
  EXPECT_EQ(p.Apply(train[0]).num_frames(), 20);
  const std::vector<SeriesLength> shorter = {LengthOf(train[0])};
  EXPECT_THAT(testing::MessageOf<InputError>([&] { p.CheckLengths(shorter, "applied to"); }),
              HasSubstr("expected a window of at most 20 frames (the longest demonstration it is "
                        "applied to), found one of 29 frames"));
  p.CheckLengths({}, "applied to");  // Nothing to check against.
}

TEST(FeaturesPipeline, MedianRepeatIsAtMostOneHundred) {
  EXPECT_THAT(testing::MessageOf<InputError>(
                  [] { Spec(R"([{"median": {"window": 3, "repeat": 2000000000}}])"); }),
              HasSubstr("p.json:/0/median/repeat: expected an integer in [1, 100], found "
                        "2000000000"));
  EXPECT_EQ(Spec(R"([{"median": {"window": 3, "repeat": 100}}])").size(), 1u);
}

TEST(FeaturesPipeline, ApplyChecksTheChannels) {
  const TimeSeries x = Random(10, 2, 4, true);
  Pipeline p = Spec(R"([{"median": {"window": 3}}])");
  p.Fit({&x, 1});
  const TimeSeries y = Random(10, 3, 4, true);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { p.Apply(y); }),
              HasSubstr("pipeline input: expected the channels [bend_0, press_1], found [bend_0, "
                        "press_1, bend_2]"));
}

TEST(FeaturesPipeline, FittedJsonRoundTripsExactly) {
  std::vector<TimeSeries> demos;
  for (unsigned s = 0; s < 3; ++s) demos.push_back(Random(40, 4, 10 + s, false));
  Pipeline p = Spec(R"([{"median": {"window": 5, "channels": "bend_*"}},
                        {"savgol": {"window": 5, "polyorder": 2, "channels": "press_*"}},
                        {"velocity": {"append": true, "channels": ["bend_0"]}},
                        {"scale": {"type": "z-score"}},
                        {"select": {"drop": "press_3"}}])");
  p.Fit(demos);
  const io::Json json = PipelineToJson(p);
  EXPECT_EQ(json["input"][0], (io::Json{{"name", "bend_0"}, {"unit", "deg"}}));
  EXPECT_EQ(json["output"].back(), (io::Json{{"name", "bend_0_velocity"}, {"unit", "deg/s"}}));
  EXPECT_EQ(json["steps"][3]["scale"]["fitted"]["type"], "z_score");
  const Pipeline q = RoundTrip(p);
  EXPECT_EQ(PipelineToJson(q).dump(), json.dump());
  for (const auto& d : demos) ExpectIdentical(q.Apply(d).frames(), p.Apply(d).frames(), "reloaded");

  apprentice::testing::TempDir dir;
  const Provenance prov = CurrentProvenance("test", std::nullopt, 1);
  WritePipelineFile(dir / "f.json", p, prov);
  const PipelineFile f = ReadPipelineFile(dir / "f.json");
  EXPECT_EQ(f.header.kind, "pipeline");
  EXPECT_EQ(f.header.version, 1);
  EXPECT_EQ(f.header.provenance, prov);
  EXPECT_EQ(PipelineToJson(f.pipeline).dump(), json.dump());
  // A fitted file is also a specification (refitting gives the same file).
  Pipeline r = ReadPipelineSpec(dir / "f.json");
  r.Fit(demos);
  EXPECT_EQ(PipelineToJson(r).dump(), json.dump());
}

TEST(FeaturesPipeline, FileErrorsNameThePointer) {
  apprentice::testing::TempDir dir;
  dir.Write("spec.json", R"([{"scale": {}}])");
  EXPECT_THAT(
      apprentice::testing::MessageOf<InputError>([&] { ReadPipelineFile(dir / "spec.json"); }),
      HasSubstr("spec.json:/: expected a fitted pipeline (a model file of kind \"pipeline\""));
  // A fitted file whose learning step lost its parameters.
  const TimeSeries x = Random(10, 2, 5, true);
  Pipeline p = Spec(R"([{"median": {"window": 3}}, {"scale": {}}])");
  p.Fit({&x, 1});
  WritePipelineFile(dir / "f.json", p, CurrentProvenance("", std::nullopt, 1));
  io::Json j = io::Json::parse(io::ReadJsonFile(dir / "f.json").root().raw().dump());
  io::Json broken = j;
  broken["steps"][1]["scale"].erase("fitted");
  dir.Write("unfitted.json", io::DumpJson(broken));
  EXPECT_THAT(
      apprentice::testing::MessageOf<InputError>([&] { ReadPipelineFile(dir / "unfitted.json"); }),
      HasSubstr("unfitted.json:/steps/1/scale: missing member \"fitted\" (the step has not "
                "been fitted)"));
  broken = j;
  broken["steps"][1]["scale"]["fitted"]["scale"][0] = 0;
  dir.Write("zero.json", io::DumpJson(broken));
  EXPECT_THAT(
      apprentice::testing::MessageOf<InputError>([&] { ReadPipelineFile(dir / "zero.json"); }),
      HasSubstr("zero.json:/steps/1/scale/fitted/scale/0: expected a positive number"));
  broken = j;
  broken["steps"][1]["scale"]["fitted"]["scale"] = {1.0};
  broken["steps"][1]["scale"]["fitted"]["offset"] = {1.0};
  dir.Write("short.json", io::DumpJson(broken));
  EXPECT_THAT(
      apprentice::testing::MessageOf<InputError>([&] { ReadPipelineFile(dir / "short.json"); }),
      HasSubstr("short.json:/steps/1/scale/fitted: expected 2 fitted channels"));
  broken = j;
  broken["output"][0] = "renamed";
  dir.Write("output.json", io::DumpJson(broken));
  EXPECT_THAT(
      apprentice::testing::MessageOf<InputError>([&] { ReadPipelineFile(dir / "output.json"); }),
      HasSubstr("output.json:/output: expected the channels the steps produce, [bend_0, "
                "press_1], found [renamed, press_1]"));
  broken = j;
  broken["steps"][0]["median"]["window"] = 4;
  dir.Write("window.json", io::DumpJson(broken));
  EXPECT_THAT(
      apprentice::testing::MessageOf<InputError>([&] { ReadPipelineFile(dir / "window.json"); }),
      HasSubstr("window.json:/steps/0/median/window: expected an odd window, found 4"));
  broken = j;
  broken["kind"] = "hmm";
  dir.Write("kind.json", io::DumpJson(broken));
  EXPECT_THAT(
      apprentice::testing::MessageOf<InputError>([&] { ReadPipelineFile(dir / "kind.json"); }),
      HasSubstr("kind.json:/kind"));
}

// Whole pipelines, streaming against batch, on random series of random
// lengths, with the stream reused across sequences (Finish resets it) and
// the per-push latency bound checked.
TEST(FeaturesPipeline, StreamingEqualsBatchOnRandomPipelines) {
  const std::vector<std::string> pipelines = {
      kSeed001,
      R"([])",
      R"([{"select": {"keep": ["press_*", "bend_*"]}}, {"moving_average": {"window": 3}},
          {"acceleration": {"append": true, "channels": "bend_*"}}, {"scale": {"type": "z-score"}}])",
      R"([{"median": {"window": 5, "channels": "press_*"}}, {"savgol": {"window": 7, "polyorder": 2,
          "channels": "bend_*"}}, {"velocity": {}}, {"gaussian": {"sigma": 3, "channels": "*_velocity"}},
          {"scale": {"channels": ["bend_0_velocity"]}}])",
      R"([{"resample": {"rate_hz": 60}}, {"velocity": {"append": true}}, {"gaussian": {"sigma": 1}},
          {"pca": {"components": 3, "channels": "*_velocity"}}, {"downsample": {"factor": 2}}])",
  };
  std::mt19937_64 rng(77);
  for (const auto& text : pipelines) {
    for (bool rate : {true, false}) {
      std::vector<TimeSeries> train;
      for (unsigned s = 0; s < 3; ++s) train.push_back(Random(25 + 5 * s, 4, 40 + s, rate));
      Pipeline p = Spec(text);
      p.Fit(train);
      StreamingPipeline s(p, train[0].rate_hz());
      for (int trial = 0; trial < 4; ++trial) {
        const auto n = static_cast<Eigen::Index>(8 + rng() % 60);
        const TimeSeries x = Random(n, 4, static_cast<unsigned>(rng()), rate);
        const TimeSeries batch = p.Apply(x);
        std::vector<double> values, times;
        auto take = [&](const StreamOutput& o) {
          for (Eigen::Index i = 0; i < o.size(); ++i) {
            times.push_back(o.times[static_cast<size_t>(i)]);
            for (Eigen::Index c = 0; c < o.frames.cols(); ++c) values.push_back(o.frames(i, c));
          }
        };
        // Part of the sequences are abandoned half-way (Reset) before the real run.
        if (trial % 2 == 1) {
          for (int64_t t = 0; t < n / 2; ++t) {
            const auto r = x.frames().row(t);
            s.Push(x.Time(t) - 100.0, {r.data(), 4});
          }
          s.Reset();
        }
        for (int64_t t = 0; t < n; ++t) {
          const auto r = x.frames().row(t);
          take(s.Push(x.Time(t), {r.data(), 4}));
          if (p.keeps_time_axis()) {
            EXPECT_GE(static_cast<Eigen::Index>(times.size()), t + 1 - p.latency());
          }
        }
        take(s.Finish());
        ASSERT_EQ(static_cast<int64_t>(times.size()), batch.num_frames()) << text;
        FrameMatrix m(batch.num_frames(), batch.num_channels());
        for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = values[static_cast<size_t>(i)];
        ExpectIdentical(m, batch.frames(), text);
        for (int64_t t = 0; t < batch.num_frames(); ++t) {
          EXPECT_EQ(times[static_cast<size_t>(t)], batch.Time(t));
        }
      }
    }
  }
}

TEST(FeaturesPipeline, StreamingRejectsBadFramesAndTimes) {
  const TimeSeries x = Random(20, 2, 6, true);
  Pipeline p = Spec(kSeed001);
  p.Fit({&x, 1});
  StreamingPipeline s(p, 100.0);
  EXPECT_EQ(s.num_input_channels(), 2);
  EXPECT_EQ(s.num_output_channels(), 4);
  const double frame[2] = {0.1, 0.2};
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] {
                s.Push(0.0, {frame, 1});
              }),
              HasSubstr("a frame of 1 values, expected 2"));
  s.Push(0.0, frame);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { s.Push(0.0, frame); }),
              HasSubstr("time 0, expected a finite time after the previous frame's 0"));
  // The failed push reset the stream: a single frame is too short for the velocity.
  s.Push(1.0, frame);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { s.Finish(); }),
              HasSubstr("derivative"));
  // And the stream works again afterwards.
  for (int t = 0; t < 3; ++t) s.Push(t, frame);
  EXPECT_EQ(s.Finish().size(), 3);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { StreamingPipeline bad(p, 0.0); }),
              HasSubstr("expected a positive finite input rate, found 0"));
}

}  // namespace
}  // namespace apprentice::features
