// SPDX-License-Identifier: Apache-2.0
#include "apprentice/signal/scaling.h"
#include "signal_test_util.h"
#include "test_util.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "apprentice/signal/pca.h"

namespace apprentice::signal {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using testing::kNaN;
using testing::Matches;
using testing::RandomFrames;
using testing::ReadFixture;

// The training sequences of the fixtures: nan_input rows [0, 25), [25, 45), [45, 60).
std::vector<FrameMatrix> TrainingSequences() {
  const FrameMatrix x = ReadFixture("nan_input.csv");
  return {x.middleRows(0, 25), x.middleRows(25, 20), x.middleRows(45, 15)};
}

Scaling Fit(ScalingType type) {
  ScalingFitter fitter(type, 3);
  for (const auto& s : TrainingSequences()) fitter.Add(s);
  return fitter.Finish();
}

FrameMatrix Params(const Scaling& s) {
  FrameMatrix m(2, s.num_channels());
  m.row(0) = s.offset.transpose();
  m.row(1) = s.scale.transpose();
  return m;
}

TEST(SignalScaling, MinMaxAveragesThePerSequenceMinimaAndMaxima) {
  const Scaling s = Fit(ScalingType::kMinMax);
  EXPECT_EQ(s.type, ScalingType::kMinMax);
  // Seed 001 section 4.3: offset = mean over sequences of numpy.nanmin, scale = mean of
  // numpy.nanmax - offset (fixture script, "minmax_params.csv").
  EXPECT_TRUE(Matches(Params(s), ReadFixture("minmax_params.csv")));
  // (input - offset) / scale
  EXPECT_TRUE(
      Matches(ApplyScaling(s, ReadFixture("input.csv")), ReadFixture("minmax_applied.csv")));
}

TEST(SignalScaling, ZScorePoolsAllTrainingFrames) {
  const Scaling s = Fit(ScalingType::kZScore);
  // numpy.nanmean / numpy.nanstd (ddof=0) over all training frames.
  EXPECT_TRUE(Matches(Params(s), ReadFixture("zscore_params.csv")));
  EXPECT_TRUE(
      Matches(ApplyScaling(s, ReadFixture("input.csv")), ReadFixture("zscore_applied.csv")));
}

TEST(SignalScaling, SequenceWithAnAllNanChannelDoesNotCountForIt) {
  FrameMatrix a(2, 2), b(2, 2);
  a << 0.0, kNaN, 2.0, kNaN;
  b << 4.0, 1.0, 8.0, 3.0;
  ScalingFitter fitter(ScalingType::kMinMax, 2);
  fitter.Add(a);
  fitter.Add(b);
  fitter.Add(FrameMatrix(0, 2));  // an empty sequence counts for nothing
  const Scaling s = fitter.Finish();
  EXPECT_EQ(s.offset(0), 2.0);  // (0 + 4) / 2
  EXPECT_EQ(s.scale(0), 3.0);   // (2 + 8) / 2 - 2
  EXPECT_EQ(s.offset(1), 1.0);  // only b
  EXPECT_EQ(s.scale(1), 2.0);
}

// The per-chunk form of a distributed fit (docs/distributed.md): a fitter
// merged from a byte round trip of another is the fitter that added both
// sequences itself (one sequence per side: the same update, bit for bit);
// bytes of another kind are refused.
TEST(SignalScaling, MergeOfBytesEqualsAddingTheSequences) {
  const FrameMatrix a = RandomFrames(20, 3, 1, 0.1), b = RandomFrames(7, 3, 2, 0.1);
  for (ScalingType type : {ScalingType::kMinMax, ScalingType::kZScore}) {
    ScalingFitter both(type, 3), first(type, 3), second(type, 3);
    both.Add(a);
    both.Add(b);
    first.Add(a);
    second.Add(b);
    first.Merge(ScalingFitter::FromBytes(second.ToBytes()));
    const Scaling x = both.Finish(), y = first.Finish();
    EXPECT_EQ(x.offset, y.offset);
    EXPECT_EQ(x.scale, y.scale);
  }
  EXPECT_THAT(
      InvalidArgumentMessage([] {
        ScalingFitter(ScalingType::kMinMax, 2).Merge(ScalingFitter(ScalingType::kZScore, 2));
      }),
      ::testing::HasSubstr("cannot merge a z_score fitter of 2 channels"));
  EXPECT_THROW(ScalingFitter::FromBytes("not a fitter"), Error);
  EXPECT_THROW(ScalingFitter::FromBytes(PcaFitter(2).ToBytes()), Error);
}

TEST(SignalScaling, ConstantChannelsGetScaleOneNotNan) {
  FrameMatrix x(4, 2);
  x << 5.0, 1.0, 5.0, 2.0, 5.0, 3.0, 5.0, 4.0;
  for (ScalingType type : {ScalingType::kMinMax, ScalingType::kZScore}) {
    ScalingFitter fitter(type, 2);
    fitter.Add(x);
    const Scaling s = fitter.Finish();
    EXPECT_EQ(s.offset(0), 5.0);
    EXPECT_EQ(s.scale(0), 1.0);
    const FrameMatrix y = ApplyScaling(s, x);
    for (Eigen::Index t = 0; t < 4; ++t) EXPECT_EQ(y(t, 0), 0.0);
    EXPECT_TRUE(y.allFinite());
  }
}

TEST(SignalScaling, ApplyKeepsNanAndTheStreamingFormMatches) {
  const Scaling s = Fit(ScalingType::kMinMax);
  const FrameMatrix x = ReadFixture("nan_input.csv");
  const FrameMatrix y = ApplyScaling(s, x);
  std::vector<double> out(3);
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    ApplyScaling(s, {x.row(t).data(), 3}, out);
    for (Eigen::Index c = 0; c < 3; ++c) {
      EXPECT_EQ(std::isnan(y(t, c)), std::isnan(x(t, c)));
      if (!std::isnan(y(t, c))) {
        EXPECT_EQ(out[static_cast<size_t>(c)], y(t, c));
      }
    }
  }
  // The inverse recovers the input.
  EXPECT_TRUE(Matches(InvertScaling(s, ApplyScaling(s, ReadFixture("input.csv"))),
                      ReadFixture("input.csv"), 1e-13));
  auto ts = TimeSeries::WithRate(ReadFixture("input.csv"), {{"a", ""}, {"b", ""}, {"c", ""}}, 10.0);
  EXPECT_EQ(ApplyScaling(s, ts).frames(), ApplyScaling(s, ts.frames()));
  EXPECT_EQ(ApplyScaling(s, ts).channels(), ts.channels());
}

TEST(SignalScaling, FitScalingOverSeries) {
  std::vector<TimeSeries> series;
  for (const auto& f : TrainingSequences()) {
    series.push_back(TimeSeries::WithRate(f, {{"a", ""}, {"b", ""}, {"c", ""}}, 10.0));
  }
  const Scaling s = FitScaling(ScalingType::kMinMax, series);
  EXPECT_EQ(s.offset, Fit(ScalingType::kMinMax).offset);
  EXPECT_EQ(s.scale, Fit(ScalingType::kMinMax).scale);
  EXPECT_EQ(InvalidArgumentMessage([&] { FitScaling(ScalingType::kZScore, {}); }),
            "scaling fit: expected at least one training sequence, found none");
  series.push_back(TimeSeries::WithRate(FrameMatrix(2, 1), {{"a", ""}}, 10.0));
  EXPECT_EQ(InvalidArgumentMessage([&] { FitScaling(ScalingType::kZScore, series); }),
            "scaling fit: sequence 3 has 1 channels, expected 3 (as sequence 0)");
}

TEST(SignalScaling, InvalidUse) {
  FrameMatrix nan_channel(3, 2);
  nan_channel << 1.0, kNaN, 2.0, kNaN, 3.0, kNaN;
  ScalingFitter fitter(ScalingType::kZScore, 2);
  fitter.Add(nan_channel);
  EXPECT_EQ(InvalidArgumentMessage([&] { fitter.Finish(); }),
            "scaling fit: channel 1 has no value in the training sequences (all NaN or no "
            "frames), expected at least one");
  EXPECT_EQ(InvalidArgumentMessage([&] { fitter.Add(FrameMatrix(2, 3)); }),
            "scaling fit: expected 2 channels, found 3");
  const Scaling s = Fit(ScalingType::kMinMax);
  EXPECT_EQ(InvalidArgumentMessage([&] { ApplyScaling(s, FrameMatrix(2, 2)); }),
            "scaling: expected 3 channels, found 2");
  std::vector<double> out(3);
  EXPECT_EQ(InvalidArgumentMessage([&] { ApplyScaling(s, std::vector<double>{1.0}, out); }),
            "scaling: expected 3 channels, found 1");
  Scaling bad = s;
  bad.scale(1) = 0.0;
  EXPECT_EQ(InvalidArgumentMessage([&] { Validate(bad); }),
            "scaling scale 1: expected a positive finite number, found 0");
  bad = s;
  bad.offset(2) = kNaN;
  EXPECT_EQ(InvalidArgumentMessage([&] { ApplyScaling(bad, FrameMatrix(1, 3)); }),
            "scaling offset 2: expected a finite number, found nan");
  bad = s;
  bad.scale.resize(2);
  EXPECT_EQ(InvalidArgumentMessage([&] { Validate(bad); }),
            "scaling: 3 offsets and 2 scales, expected one of each per channel");
}

}  // namespace
}  // namespace apprentice::signal
