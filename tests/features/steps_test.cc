// SPDX-License-Identifier: Apache-2.0
// The pipeline steps one at a time: parsing (errors with JSON pointers),
// channel selection, each step against the signal function it wraps, and the
// streaming form against the batch form (bit for bit) on seeded random data.

#include "apprentice/features/steps.h"
#include "apprentice/features/pipeline.h"
#include "signal/signal_test_util.h"
#include "test_util.h"

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/signal/derivative.h"
#include "apprentice/signal/gaussian.h"
#include "apprentice/signal/median.h"
#include "apprentice/signal/moving_average.h"
#include "apprentice/signal/pca.h"
#include "apprentice/signal/resample.h"
#include "apprentice/signal/savgol.h"
#include "apprentice/signal/scaling.h"

namespace apprentice::features {
namespace {

using signal::testing::ExpectIdentical;
using signal::testing::RandomFrames;
using ::testing::HasSubstr;

Pipeline Spec(const std::string& text) {
  const io::JsonDocument doc = io::ParseJson(text, "p.json");
  return Pipeline::FromSpec(doc.root());
}

std::string SpecError(const std::string& text) {
  return apprentice::testing::MessageOf<InputError>([&] { Spec(text); });
}

std::vector<Channel> Channels(const std::vector<std::string>& names) {
  std::vector<Channel> out;
  for (const auto& n : names) out.push_back({n, "deg"});
  return out;
}

// Random times with steps in [0.005, 0.015) s.
std::vector<double> RandomTimes(Eigen::Index n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.005, 0.015);
  std::vector<double> t(static_cast<size_t>(n));
  double now = 0.25;
  for (auto& v : t) v = (now += u(rng));
  return t;
}

TimeSeries RandomSeries(Eigen::Index n, const std::vector<std::string>& names, unsigned seed,
                        bool with_rate) {
  FrameMatrix x = RandomFrames(n, static_cast<Eigen::Index>(names.size()), seed);
  if (with_rate) return TimeSeries::WithRate(std::move(x), Channels(names), 50.0, 1.5);
  return TimeSeries::WithTimestamps(std::move(x), Channels(names), RandomTimes(n, seed + 1));
}

// Streams `series` through `pipeline` frame by frame and returns the output
// frames and times; checks that at most latency() frames are held back (for
// pipelines that keep the rate).
std::pair<FrameMatrix, std::vector<double>> StreamSeries(const Pipeline& pipeline,
                                                         const TimeSeries& series) {
  StreamingPipeline s(pipeline, series.rate_hz());
  const auto width = static_cast<Eigen::Index>(pipeline.output_channels().size());
  std::vector<double> values, times;
  auto take = [&](const StreamOutput& out) {
    EXPECT_EQ(out.frames.cols(), width);
    for (Eigen::Index i = 0; i < out.size(); ++i) {
      times.push_back(out.times[static_cast<size_t>(i)]);
      for (Eigen::Index c = 0; c < width; ++c) values.push_back(out.frames(i, c));
    }
  };
  for (int64_t t = 0; t < series.num_frames(); ++t) {
    const auto row = series.frames().row(t);
    take(s.Push(series.Time(t),
                std::span<const double>(row.data(), static_cast<size_t>(row.size()))));
    if (pipeline.keeps_time_axis()) {
      EXPECT_GE(static_cast<Eigen::Index>(times.size()), t + 1 - s.latency())
          << "after frame " << t;
      EXPECT_LE(static_cast<Eigen::Index>(times.size()), t + 1);
    }
  }
  take(s.Finish());
  const auto rows = static_cast<Eigen::Index>(times.size());
  FrameMatrix m(rows, width);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = values[static_cast<size_t>(i)];
  return {m, times};
}

void ExpectStreamingEqualsBatch(const Pipeline& p, const TimeSeries& series,
                                const std::string& what) {
  const TimeSeries batch = p.Apply(series);
  const auto [frames, times] = StreamSeries(p, series);
  ExpectIdentical(frames, batch.frames(), what);
  ASSERT_EQ(static_cast<int64_t>(times.size()), batch.num_frames()) << what;
  for (int64_t t = 0; t < batch.num_frames(); ++t) {
    // A rate series' times are start + t / rate, which a downsampler's block
    // times (the input frames' times) meet only to rounding.
    if (p.keeps_time_axis()) {
      EXPECT_EQ(times[static_cast<size_t>(t)], batch.Time(t)) << what << " frame " << t;
    } else {
      EXPECT_NEAR(times[static_cast<size_t>(t)], batch.Time(t), 1e-12) << what << " frame " << t;
    }
  }
}

TEST(FeaturesGlob, MatchesStarsAndQuestionMarks) {
  EXPECT_TRUE(MatchGlob("bend_*", "bend_index"));
  EXPECT_TRUE(MatchGlob("bend_*", "bend_"));
  EXPECT_FALSE(MatchGlob("bend_*", "press_index"));
  EXPECT_TRUE(MatchGlob("*_x", "hand_x"));
  EXPECT_FALSE(MatchGlob("*_x", "hand_x2"));
  EXPECT_TRUE(MatchGlob("?and*x", "hand_x"));
  EXPECT_TRUE(MatchGlob("*a*b*", "xxaxxbxx"));
  EXPECT_FALSE(MatchGlob("*a*b*", "xxbxxaxx"));
  EXPECT_TRUE(MatchGlob("exact", "exact"));
  EXPECT_FALSE(MatchGlob("exact", "exactly"));
  EXPECT_TRUE(MatchGlob("*", ""));
  EXPECT_FALSE(MatchGlob("?", ""));
}

TEST(FeaturesGlob, SelectsInPatternOrOrInputOrder) {
  const auto ch = Channels({"a1", "b1", "a2", "b2"});
  const std::vector<std::string> patterns = {"b*", "a1", "b1"};
  EXPECT_EQ(SelectChannels(ch, patterns, false), (std::vector<Eigen::Index>{1, 3, 0}));
  EXPECT_EQ(SelectChannels(ch, patterns, true), (std::vector<Eigen::Index>{0, 1, 3}));
  const std::vector<std::string> none = {"c*"};
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { SelectChannels(ch, none, true); }),
              HasSubstr("expected a name or pattern matching one of a1, b1, a2, b2, found \"c*\""));
}

TEST(FeaturesParse, ErrorsNameThePointer) {
  EXPECT_THAT(
      SpecError(R"([{"median": {"window": 7}}, {"blur": {}}])"),
      HasSubstr("p.json:/1/blur: unknown step \"blur\", expected one of: median, gaussian"));
  EXPECT_THAT(SpecError(R"([{"median": {"window": 7, "windw": 3}}])"),
              HasSubstr("p.json:/0/median/windw: unknown member \"windw\""));
  EXPECT_THAT(SpecError(R"([{"median": {"repeat": 2}}])"),
              HasSubstr("p.json:/0/median: missing member \"window\""));
  EXPECT_THAT(SpecError(R"([{"median": {"window": 6}}])"),
              HasSubstr("p.json:/0/median/window: expected an odd window, found 6"));
  EXPECT_THAT(SpecError(R"([{"median": {"window": 0}}])"), HasSubstr("p.json:/0/median/window"));
  EXPECT_THAT(SpecError(R"([{"gaussian": {"sigma": -1}}])"),
              HasSubstr("p.json:/0/gaussian/sigma: expected a positive number"));
  EXPECT_THAT(SpecError(R"([{"gaussian": {"sigma": 1, "mode": "reflection"}}])"),
              HasSubstr("p.json:/0/gaussian/mode:"));
  EXPECT_THAT(SpecError(R"([{"gaussian": {"sigma": 1, "mode": "interp"}}])"),
              HasSubstr("p.json:/0/gaussian:"));
  EXPECT_THAT(SpecError(R"([{"savgol": {"window": 5, "polyorder": 5}}])"),
              HasSubstr("p.json:/0/savgol:"));
  EXPECT_THAT(SpecError(R"([{"scale": {"type": "minmax"}}])"),
              HasSubstr("p.json:/0/scale/type: expected \"min-max\" or \"z-score\""));
  EXPECT_THAT(SpecError(R"([{"select": {}}])"),
              HasSubstr("p.json:/0/select: expected a member \"keep\" or \"drop\""));
  EXPECT_THAT(SpecError(R"([{"velocity": {"channels": []}}])"),
              HasSubstr("p.json:/0/velocity/channels: expected a non-empty list"));
  EXPECT_THAT(SpecError(R"([{"median": {"window": 3}, "gaussian": {"sigma": 1}}])"),
              HasSubstr("p.json:/0: expected a step: an object with one member"));
  EXPECT_THAT(SpecError(R"({"median": {"window": 3}})"),
              HasSubstr("p.json:/: expected a pipeline: an array of steps"));
  EXPECT_THAT(SpecError(R"([{"velocity": {"append": 1}}])"),
              HasSubstr("p.json:/0/velocity/append: expected true or false"));
}

TEST(FeaturesParse, BareNamesTakeTheDefaults) {
  Pipeline p = Spec(R"(["velocity", {"scale": null}])");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p.step(0).ToJson().dump(), R"({"velocity":{"append":false}})");
  EXPECT_EQ(p.step(1).ToJson().dump(), R"({"scale":{"type":"min-max"}})");
  EXPECT_THAT(SpecError(R"(["median"])"), HasSubstr("missing member \"window\""));
}

TEST(FeaturesParse, ToJsonMakesEveryParameterExplicit) {
  Pipeline p = Spec(R"([{"median": {"window": 7, "repeat": 2}}, {"gaussian": {"sigma": 2}},
                        {"savgol": {"window": 5, "polyorder": 2, "channels": "a*"}}])");
  EXPECT_EQ(p.step(0).ToJson().dump(),
            R"({"median":{"window":7,"repeat":2,"mode":"reflect","cval":0.0,"nan":"ignore"}})");
  EXPECT_EQ(
      p.step(1).ToJson().dump(),
      R"({"gaussian":{"sigma":2.0,"truncate":4.0,"mode":"reflect","cval":0.0,"nan":"ignore"}})");
  EXPECT_EQ(
      p.step(2).ToJson().dump(),
      R"({"savgol":{"window":5,"polyorder":2,"deriv":0,"delta":1.0,"mode":"interp","cval":0.0,"channels":["a*"]}})");
}

TEST(FeaturesSteps, FiltersOnlyTheSelectedChannels) {
  const TimeSeries x = RandomSeries(60, {"bend_a", "press_a", "bend_b"}, 11, false);
  Pipeline p = Spec(R"([{"median": {"window": 5, "channels": ["bend_*"]}},
                        {"gaussian": {"sigma": 1.5, "channels": ["press_a"]}}])");
  p.Fit(std::span<const TimeSeries>(&x, 1));
  const TimeSeries y = p.Apply(x);
  // Reference: the signal functions on the selected columns; the others unchanged.
  const FrameMatrix bend = x.frames()(Eigen::all, std::vector<Eigen::Index>{0, 2});
  const FrameMatrix median = signal::MedianFilter(bend, {.window = 5});
  const FrameMatrix press = signal::GaussianFilter(FrameMatrix(x.frames().col(1)), {.sigma = 1.5});
  ExpectIdentical(y.frames().col(0), median.col(0), "bend_a");
  ExpectIdentical(y.frames().col(2), median.col(1), "bend_b");
  ExpectIdentical(y.frames().col(1), press, "press_a");
  EXPECT_EQ(y.channels(), x.channels());
  EXPECT_EQ(y.timestamps(), x.timestamps());
}

TEST(FeaturesSteps, VelocityReplacesOrAppends) {
  const TimeSeries x = RandomSeries(40, {"x", "y", "g"}, 12, true);
  Pipeline replace = Spec(R"([{"velocity": {"channels": ["x", "y"]}}])");
  replace.Fit(std::span<const TimeSeries>(&x, 1));
  const TimeSeries r = replace.Apply(x);
  ASSERT_EQ(r.num_channels(), 3);
  EXPECT_EQ(r.channels()[0], (Channel{"x_velocity", "deg/s"}));
  EXPECT_EQ(r.channels()[2], (Channel{"g", "deg"}));
  // numpy.gradient(x, 1/50) via signal::Gradient (tested against numpy there).
  const FrameMatrix v = signal::Gradient(x.frames().leftCols(2), 1.0 / 50.0);
  ExpectIdentical(r.frames().leftCols(2), v, "velocity");
  ExpectIdentical(r.frames().col(2), x.frames().col(2), "untouched");

  Pipeline append = Spec(R"([{"acceleration": {"append": true, "channels": "g"}}])");
  append.Fit(std::span<const TimeSeries>(&x, 1));
  const TimeSeries a = append.Apply(x);
  ASSERT_EQ(a.num_channels(), 4);
  EXPECT_EQ(a.channels()[3], (Channel{"g_acceleration", "deg/s^2"}));
  const FrameMatrix g = x.frames().col(2);
  ExpectIdentical(a.frames().col(3), signal::Gradient(signal::Gradient(g, 0.02), 0.02), "accel");
  ExpectIdentical(a.frames().leftCols(3), x.frames(), "kept");
}

TEST(FeaturesSteps, ScaleFitsOnTheSelectedChannels) {
  std::vector<TimeSeries> train;
  for (unsigned s = 0; s < 3; ++s)
    train.push_back(RandomSeries(30 + 7 * s, {"a", "b", "c"}, s, true));
  for (const char* type : {"min-max", "z-score"}) {
    Pipeline p =
        Spec(std::string(R"([{"scale": {"type": ")") + type + R"(", "channels": ["a", "c"]}}])");
    EXPECT_FALSE(p.fitted());
    p.Fit(train);
    ASSERT_TRUE(p.fitted());
    // Reference: signal::FitScaling on the selected columns (tested against numpy there).
    std::vector<TimeSeries> ac;
    for (const auto& t : train) {
      ac.push_back(TimeSeries::WithRate(t.frames()(Eigen::all, std::vector<Eigen::Index>{0, 2}),
                                        Channels({"a", "c"}), 50.0));
    }
    const signal::Scaling s =
        signal::FitScaling(std::string(type) == "min-max" ? signal::ScalingType::kMinMax
                                                          : signal::ScalingType::kZScore,
                           ac);
    const TimeSeries y = p.Apply(train[1]);
    const FrameMatrix expected = signal::ApplyScaling(s, ac[1].frames());
    ExpectIdentical(y.frames().col(0), expected.col(0), "a");
    ExpectIdentical(y.frames().col(2), expected.col(1), "c");
    ExpectIdentical(y.frames().col(1), train[1].frames().col(1), "b untouched");
  }
}

TEST(FeaturesSteps, SelectKeepsDropsAndReorders) {
  const TimeSeries x = RandomSeries(10, {"a1", "b1", "a2", "b2"}, 13, true);
  Pipeline keep = Spec(R"([{"select": {"keep": ["b*", "a1"]}}])");
  keep.Fit(std::span<const TimeSeries>(&x, 1));
  const TimeSeries k = keep.Apply(x);
  ASSERT_EQ(k.num_channels(), 3);
  EXPECT_EQ(k.channels()[0].name, "b1");
  EXPECT_EQ(k.channels()[1].name, "b2");
  EXPECT_EQ(k.channels()[2].name, "a1");
  ExpectIdentical(k.frames().col(1), x.frames().col(3), "b2");
  Pipeline drop = Spec(R"([{"select": {"drop": "*2"}}])");
  drop.Fit(std::span<const TimeSeries>(&x, 1));
  EXPECT_EQ(drop.output_channels(), Channels({"a1", "b1"}));
  Pipeline all = Spec(R"([{"select": {"drop": "*"}}])");
  EXPECT_THAT(apprentice::testing::MessageOf<InputError>(
                  [&] { all.Fit(std::span<const TimeSeries>(&x, 1)); }),
              HasSubstr("p.json:/0: step select on channels [a1, b1, a2, b2]: select: expected at "
                        "least one channel left"));
}

TEST(FeaturesSteps, BindErrorsNameTheStep) {
  const TimeSeries x = RandomSeries(10, {"x", "y"}, 14, true);
  Pipeline p =
      Spec(R"([{"velocity": {"append": true}}, {"median": {"window": 3, "channels": ["z*"]}}])");
  EXPECT_THAT(apprentice::testing::MessageOf<InputError>(
                  [&] { p.Fit(std::span<const TimeSeries>(&x, 1)); }),
              HasSubstr("p.json:/1: step median on channels [x, y, x_velocity, y_velocity]: "
                        "channels: expected a name or pattern matching one of"));
  Pipeline twice =
      Spec(R"([{"velocity": {"append": true}}, {"velocity": {"append": true, "channels": "x"}}])");
  EXPECT_THAT(apprentice::testing::MessageOf<InputError>(
                  [&] { twice.Fit(std::span<const TimeSeries>(&x, 1)); }),
              HasSubstr("two channels called \"x_velocity\""));
}

// Every step, streaming against batch, on series with a rate and with
// timestamps, a subset of channels, and several lengths.
TEST(FeaturesSteps, StreamingEqualsBatchForEveryStep) {
  const std::vector<std::string> steps = {
      R"({"median": {"window": 7, "repeat": 2}})",
      R"({"median": {"window": 5, "mode": "nearest", "channels": ["c1", "c3"]}})",
      R"({"median": {"window": 3, "mode": "constant", "cval": 0.5, "nan": "propagate"}})",
      R"({"gaussian": {"sigma": 2}})",
      R"({"gaussian": {"sigma": 0.8, "mode": "mirror", "channels": "c2"}})",
      R"({"gaussian": {"sigma": 1.5, "radius": 2, "nan": "propagate"}})",
      R"({"moving_average": {"window": 5, "channels": ["c0", "c2"]}})",
      R"({"moving_average": {"window": 3, "mode": "constant", "cval": -1}})",
      R"({"savgol": {"window": 7, "polyorder": 3}})",
      R"({"savgol": {"window": 5, "polyorder": 2, "deriv": 1, "delta": 0.02, "channels": "c1"}})",
      R"({"savgol": {"window": 5, "polyorder": 2, "mode": "reflect"}})",
      R"({"velocity": {}})",
      R"({"velocity": {"append": true, "channels": ["c0", "c3"]}})",
      R"({"acceleration": {}})",
      R"({"acceleration": {"append": true, "channels": "c2"}})",
      R"({"scale": {"type": "min-max"}})",
      R"({"scale": {"type": "z-score", "channels": ["c1", "c2"]}})",
      R"({"select": {"keep": ["c3", "c0"]}})",
      R"({"pca": {"variance_fraction": 0.9}})",
      R"({"pca": {"components": 2, "whiten": true, "channels": ["c1", "c2", "c3"], "prefix": "q"}})",
      R"({"quaternion": {"channels": ["c0", "c1", "c2", "c3"]}})",
      R"({"quaternion": {"channels": ["c3", "c2", "c1", "c0"], "normalize": false}})",
      R"({"resample": {"rate_hz": 37}})",
      R"({"resample": {"rate_hz": 120, "method": "previous"}})",
      R"({"downsample": {"factor": 3, "method": "mean"}})",
      R"({"downsample": {"rate_hz": 20}})",
      R"({"negate": {"channels": ["c1", "c3"]}})",
      R"({"affine": {"scale": -2.5, "offset": 0.75, "unit": "N"}})",
      R"({"curve": {"table": [[-0.5, 1], [0, -1], [0.25, 3], [0.9, 2]], "channels": "c2"}})",
  };
  std::mt19937_64 rng(2024);
  for (const auto& step : steps) {
    Pipeline p = Spec("[" + step + "]");
    std::vector<TimeSeries> train;
    for (unsigned s = 0; s < 3; ++s)
      train.push_back(RandomSeries(20 + s, {"c0", "c1", "c2", "c3"}, 100 + s, true));
    p.Fit(train);
    for (bool rate : {true, false}) {
      for (Eigen::Index n : {Eigen::Index{7}, Eigen::Index{8}, Eigen::Index{63}}) {
        const unsigned seed = static_cast<unsigned>(rng());
        const TimeSeries x = RandomSeries(n, {"c0", "c1", "c2", "c3"}, seed, rate);
        ExpectStreamingEqualsBatch(p, x, step + (rate ? " rate " : " times ") + std::to_string(n));
      }
    }
  }
}

TEST(FeaturesSteps, StreamsWithMissingValues) {
  FrameMatrix x = RandomFrames(50, 3, 15, 0.1);
  const TimeSeries series = TimeSeries::WithRate(x, Channels({"a", "b", "c"}), 30.0);
  Pipeline p = Spec(
      R"([{"median": {"window": 5}}, {"gaussian": {"sigma": 1}}, {"velocity": {"append": true}},
                        {"scale": {"type": "z-score"}}])");
  p.Fit(std::span<const TimeSeries>(&series, 1));
  ExpectStreamingEqualsBatch(p, series, "NaN");
}

TEST(FeaturesSteps, PcaReplacesTheSelectedChannels) {
  std::vector<TimeSeries> train;
  for (unsigned s = 0; s < 3; ++s)
    train.push_back(RandomSeries(30, {"a", "b1", "b2", "c", "b3"}, 20 + s, true));
  Pipeline p = Spec(R"([{"pca": {"components": 2, "channels": "b*"}}])");
  p.Fit(train);
  ASSERT_EQ(p.output_channels().size(), 4u);
  EXPECT_EQ(p.output_channels()[1], (Channel{"pc0", ""}));
  EXPECT_EQ(p.output_channels()[2], (Channel{"pc1", ""}));
  EXPECT_EQ(p.output_channels()[3].name, "c");
  // Reference: signal::FitPca / Project on the selected columns (tested against sklearn there).
  std::vector<TimeSeries> b;
  const std::vector<Eigen::Index> cols = {1, 2, 4};
  for (const auto& t : train) {
    b.push_back(
        TimeSeries::WithRate(t.frames()(Eigen::all, cols), Channels({"b1", "b2", "b3"}), 50.0));
  }
  const signal::Pca pca = signal::FitPca(b, {.components = 2});
  const TimeSeries y = p.Apply(train[2]);
  ExpectIdentical(y.frames().middleCols(1, 2), signal::Project(pca, b[2].frames()), "scores");
  ExpectIdentical(y.frames().col(0), train[2].frames().col(0), "a");
  ExpectIdentical(y.frames().col(3), train[2].frames().col(3), "c");
  // A later step selects the components; a second PCA needs another prefix.
  Pipeline q =
      Spec(R"([{"pca": {"components": 1, "channels": "b*"}}, {"scale": {"channels": "pc*"}}])");
  q.Fit(train);
  EXPECT_EQ(q.output_channels()[1].name, "pc0");
  Pipeline twice = Spec(
      R"([{"pca": {"components": 1, "channels": "b*"}}, {"pca": {"components": 1, "channels": ["a", "c"]}}])");
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { twice.Fit(train); }),
              HasSubstr("two channels called \"pc0\""));
  EXPECT_THAT(SpecError(R"([{"pca": {"components": 2, "variance_fraction": 0.5}}])"),
              HasSubstr("p.json:/0/pca/components: expected either"));
  EXPECT_THAT(SpecError(R"([{"pca": {"variance_fraction": 1.5}}])"),
              HasSubstr("p.json:/0/pca/variance_fraction:"));
}

TEST(FeaturesSteps, QuaternionNormalisesAndKeepsTheSign) {
  // Rotation about z by 0.1*t, with the sign flipped on frames 3 and 4 and the norm 2.
  FrameMatrix x(8, 5);
  for (Eigen::Index t = 0; t < 8; ++t) {
    const double sign = (t == 3 || t == 4) ? -2.0 : 2.0;
    x.row(t) << 7.0, sign * std::cos(0.05 * t), 0.0, 0.0, sign * std::sin(0.05 * t);
  }
  const TimeSeries series = TimeSeries::WithRate(x, Channels({"g", "qw", "qx", "qy", "qz"}), 10.0);
  Pipeline p = Spec(R"([{"quaternion": {"channels": ["qw", "qx", "qy", "qz"]}}])");
  p.Fit({&series, 1});
  const TimeSeries y = p.Apply(series);
  for (Eigen::Index t = 0; t < 8; ++t) {
    // Closed form: (cos 0.05t, 0, 0, sin 0.05t), every frame positive.
    EXPECT_NEAR(y.frames()(t, 1), std::cos(0.05 * t), 1e-15) << t;
    EXPECT_NEAR(y.frames()(t, 4), std::sin(0.05 * t), 1e-15) << t;
    EXPECT_EQ(y.frames()(t, 0), 7.0);
  }
  ExpectStreamingEqualsBatch(p, series, "quaternion");
  Pipeline three = Spec(R"([{"quaternion": {"channels": ["qw", "qx", "qy"]}}])");
  EXPECT_THAT(apprentice::testing::MessageOf<InputError>([&] {
                three.Fit({&series, 1});
              }),
              HasSubstr("expected channels in groups of four (w, x, y, z), found 3 channels"));
  EXPECT_THAT(SpecError(R"(["quaternion"])"), HasSubstr("missing member \"channels\""));
}

TEST(FeaturesSteps, TimeAxisStepsEqualTheSignalFunctions) {
  const TimeSeries x = RandomSeries(45, {"a", "b"}, 30, false);
  Pipeline r = Spec(R"([{"resample": {"rate_hz": 40}}])");
  r.Fit({&x, 1});
  const TimeSeries rs = signal::ResampleToRate(x, {.rate_hz = 40});
  ExpectIdentical(r.Apply(x).frames(), rs.frames(), "resample");
  EXPECT_EQ(r.Apply(x).rate_hz(), 40.0);
  Pipeline d = Spec(R"([{"downsample": {"factor": 4, "method": "mean"}}])");
  d.Fit({&x, 1});
  ExpectIdentical(
      d.Apply(x).frames(),
      signal::Downsample(x, {.factor = 4, .method = signal::DownsampleMethod::kMean}).frames(),
      "downsample");
  Pipeline n = Spec(R"([{"normalize_length": {"frames": 10}}, {"velocity": {}}])");
  n.Fit({&x, 1});
  const TimeSeries ns = signal::NormalizeLength(x, 10);
  ExpectIdentical(n.Apply(x).frames(), signal::Gradient(ns.frames(), 1.0 / *ns.rate_hz()),
                  "normalize");
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { StreamingPipeline s(n); }),
              HasSubstr("step normalize_length (p.json:/0) has no streaming form"));
  EXPECT_THAT(
      SpecError(R"([{"downsample": {"factor": 2, "rate_hz": 5}}])"),
      HasSubstr("p.json:/0/downsample: expected exactly one of \"factor\" and \"rate_hz\""));
  EXPECT_THAT(SpecError(R"([{"resample": {"rate_hz": 5, "method": "spline"}}])"),
              HasSubstr("p.json:/0/resample/method:"));
  // "cubic" resampling and length normalisation: the signal functions, batch only.
  Pipeline c = Spec(R"([{"resample": {"rate_hz": 40, "method": "cubic"}}])");
  c.Fit({&x, 1});
  ExpectIdentical(
      c.Apply(x).frames(),
      signal::ResampleToRate(x, {.rate_hz = 40, .method = signal::Interpolation::kCubic}).frames(),
      "resample cubic");
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { StreamingPipeline s(c); }),
              HasSubstr("step resample (p.json:/0) has no streaming form"));
  Pipeline nc = Spec(R"([{"normalize_length": {"frames": 10, "method": "cubic"}}])");
  nc.Fit({&x, 1});
  ExpectIdentical(nc.Apply(x).frames(),
                  signal::NormalizeLength(x, 10, signal::Interpolation::kCubic).frames(),
                  "normalize cubic");
  EXPECT_NE(PipelineToJson(nc).dump().find("\"method\":\"cubic\""), std::string::npos);
  EXPECT_EQ(PipelineToJson(n).dump().find("method"), std::string::npos);
  EXPECT_THAT(SpecError(R"([{"normalize_length": {"frames": 10, "method": "nearest"}}])"),
              HasSubstr("p.json:/0/normalize_length/method: expected \"linear\" or \"cubic\", "
                        "found \"nearest\""));
  EXPECT_THAT(SpecError(R"([{"resample": {"rate_hz": 5, "channels": "a"}}])"),
              HasSubstr("p.json:/0/resample/channels: unknown member"));
}

TEST(FeaturesSteps, WrapDoesNotStream) {
  const TimeSeries x = RandomSeries(20, {"a"}, 16, true);
  Pipeline p = Spec(R"([{"gaussian": {"sigma": 1, "mode": "wrap"}}])");
  p.Fit(std::span<const TimeSeries>(&x, 1));
  EXPECT_EQ(p.Apply(x).num_frames(), 20);
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage([&] { StreamingPipeline s(p, 50.0); }),
              HasSubstr("step gaussian (p.json:/0)"));
}

// Unit conversions (issue 21): closed-form values, NaN kept, the unselected
// channels and the units, the JSON round trip and the refused parameters.
TEST(FeaturesSteps, UnitConversionsMapEachSelectedValue) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  FrameMatrix x(5, 2);
  x << 999, 999, 799, 1.5, kNaN, 2, 199, kNaN, 1199, -3;
  const TimeSeries raw =
      TimeSeries::WithRate(x, {{"thumb_pressure", "count"}, {"other", "deg"}}, 100.0);
  Pipeline p = Spec(R"([{"negate": {"channels": "*_pressure"}},
      {"affine": {"channels": "*_pressure", "scale": 0.005, "offset": 4.995, "unit": "N"}}])");
  p.Fit(std::span<const TimeSeries>(&raw, 1));
  const TimeSeries y = p.Apply(raw);
  EXPECT_EQ(y.channels(), (std::vector<Channel>{{"thumb_pressure", "N"}, {"other", "deg"}}));
  EXPECT_NEAR(y.frames()(0, 0), 0.0, 1e-12);
  EXPECT_NEAR(y.frames()(1, 0), 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(y.frames()(2, 0)));
  EXPECT_NEAR(y.frames()(3, 0), 4.0, 1e-12);
  EXPECT_NEAR(y.frames()(4, 0), -1.0, 1e-12);
  ExpectIdentical(y.frames().col(1), x.col(1), "unselected");

  Pipeline c = Spec(R"([{"curve": {"channels": "thumb_*", "unit": "N",
      "table": [[199, 4.0], [599, 2.0], [899, 0.5], [999, 0.0]]}}])");
  c.Fit(std::span<const TimeSeries>(&raw, 1));
  FrameMatrix z(7, 2);
  z << 749, 0, 199, 0, 599, 0, 100, 0, 2000, 0, kNaN, 0, 299, 0;
  const TimeSeries cy = c.Apply(TimeSeries::WithRate(z, raw.channels(), 100.0));
  EXPECT_DOUBLE_EQ(cy.frames()(0, 0), 1.25);  // Halfway between 599 and 899.
  EXPECT_DOUBLE_EQ(cy.frames()(1, 0), 4.0);   // The first point itself.
  EXPECT_DOUBLE_EQ(cy.frames()(2, 0), 2.0);   // An inner point.
  EXPECT_DOUBLE_EQ(cy.frames()(3, 0), 4.0);   // Clamped below the table.
  EXPECT_DOUBLE_EQ(cy.frames()(4, 0), 0.0);   // Clamped above it.
  EXPECT_TRUE(std::isnan(cy.frames()(5, 0)));
  EXPECT_DOUBLE_EQ(cy.frames()(6, 0), 3.5);
  EXPECT_EQ(cy.channels()[0].unit, "N");

  // Every parameter written back, and read again to the same steps.
  EXPECT_EQ(p.step(0).ToJson().dump(), R"({"negate":{"channels":["*_pressure"]}})");
  EXPECT_EQ(p.step(1).ToJson().dump(),
            R"({"affine":{"scale":0.005,"offset":4.995,"channels":["*_pressure"],"unit":"N"}})");
  EXPECT_EQ(
      c.step(0).ToJson().dump(),
      R"({"curve":{"table":[[199.0,4.0],[599.0,2.0],[899.0,0.5],[999.0,0.0]],"channels":["thumb_*"],"unit":"N"}})");
  EXPECT_EQ(Spec(R"(["negate", "affine"])").step(1).ToJson().dump(),
            R"({"affine":{"scale":1.0,"offset":0.0}})");
  const std::string once = io::DumpJson(PipelineToJson(c));
  const io::JsonDocument doc = io::ParseJson(once, "again.json");
  EXPECT_EQ(io::DumpJson(PipelineToJson(PipelineFromJson(doc.root()))), once);
}

TEST(FeaturesParse, UnitConversionErrorsNameThePointer) {
  EXPECT_THAT(SpecError(R"([{"negate": {"scale": 2}}])"),
              HasSubstr("p.json:/0/negate/scale: unknown member \"scale\""));
  EXPECT_THAT(SpecError(R"([{"median": {"window": 3}}, {"affine": {"scale": 0}}])"),
              HasSubstr("p.json:/1/affine/scale: expected a non-zero number (0 would make the "
                        "channels the constant offset), found 0"));
  EXPECT_THAT(SpecError(R"([{"affine": {"offset": "1"}}])"),
              HasSubstr("p.json:/0/affine/offset: expected a number, found the string \"1\""));
  EXPECT_THAT(SpecError(R"([{"affine": {"unit": 3}}])"), HasSubstr("p.json:/0/affine/unit:"));
  EXPECT_THAT(SpecError(R"(["curve"])"), HasSubstr("p.json:/0: missing member \"table\""));
  EXPECT_THAT(SpecError(R"([{"curve": {"table": [[0, 1]]}}])"),
              HasSubstr("p.json:/0/curve/table: expected at least 2 points [x, y], found 1"));
  EXPECT_THAT(SpecError(R"([{"curve": {"table": {"0": 1}}}])"),
              HasSubstr("p.json:/0/curve/table: expected an array, found an object"));
  EXPECT_THAT(SpecError(R"([{"curve": {"table": [[0, 1], [1, 2, 3]]}}])"),
              HasSubstr("p.json:/0/curve/table/1: expected an array of 2 elements, found 3"));
  EXPECT_THAT(SpecError(R"([{"curve": {"table": [[0, 1], [2, 2], [2, 5]]}}])"),
              HasSubstr("p.json:/0/curve/table/2/0: expected an x above the previous point's 2 "
                        "(x strictly increasing), found 2"));
  EXPECT_THAT(SpecError(R"([{"curve": {"table": [[0, 1], [-1, 2]]}}])"),
              HasSubstr("p.json:/0/curve/table/1/0: expected an x above"));
  EXPECT_THAT(SpecError(R"([{"curve": {"table": [[0, 1], [1, null]]}}])"),
              HasSubstr("p.json:/0/curve/table/1/1: expected a number"));
  EXPECT_THAT(SpecError(R"([{"curve": {"table": [[-1e308, 1], [1e308, 2]]}}])"),
              HasSubstr("p.json:/0/curve/table/1/0: expected an x within the range of a double"));
  EXPECT_THAT(SpecError(R"([{"curve": {"table": [[0, 1], [1, 2]], "channels": []}}])"),
              HasSubstr("p.json:/0/curve/channels: expected a non-empty list"));
}

}  // namespace
}  // namespace apprentice::features
