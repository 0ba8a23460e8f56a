// SPDX-License-Identifier: Apache-2.0
// The preprocessing chain of seed 001 section 4.3 on a small example: median of
// length 7 applied twice, a Gaussian filter, the velocity by time differences,
// and min-max scaling with the minima and maxima averaged over the training
// sequences. Batch against numpy/scipy, and streaming against batch.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apprentice/signal/derivative.h"
#include "apprentice/signal/gaussian.h"
#include "apprentice/signal/median.h"
#include "apprentice/signal/scaling.h"
#include "signal_test_util.h"

namespace apprentice::signal {
namespace {

using testing::ExpectIdentical;
using testing::Matches;
using testing::ReadFixture;

constexpr MedianOptions kMedian{.window = 7, .repeat = 2};
constexpr GaussianOptions kGaussian{.sigma = 2.0};

struct Demo {
  TimeSeries positions;
};

Demo LoadDemo(int i) {
  const FrameMatrix raw = ReadFixture("chain" + std::to_string(i) + "_input.csv");
  std::vector<double> t(static_cast<size_t>(raw.rows()));
  for (Eigen::Index r = 0; r < raw.rows(); ++r) t[static_cast<size_t>(r)] = raw(r, 0);
  return {TimeSeries::WithTimestamps(raw.rightCols(3), {{"x", "m"}, {"y", "m"}, {"z", "m"}}, t)};
}

// The features before scaling: [smoothed position, velocity].
FrameMatrix Features(const TimeSeries& positions) {
  const TimeSeries smooth = GaussianFilter(MedianFilter(positions, kMedian), kGaussian);
  const TimeSeries velocity = Velocity(smooth);
  FrameMatrix f(positions.num_frames(), 6);
  f << smooth.frames(), velocity.frames();
  return f;
}

TEST(SignalChain, Seed001PreprocessingMatchesScipy) {
  const Demo demos[] = {LoadDemo(0), LoadDemo(1)};
  const FrameMatrix features[] = {Features(demos[0].positions), Features(demos[1].positions)};
  ScalingFitter fitter(ScalingType::kMinMax, 6);
  for (const auto& f : features) fitter.Add(f);
  const Scaling scaling = fitter.Finish();
  for (int i = 0; i < 2; ++i) {
    // min-max(hstack(g, numpy.gradient(g, t, axis=0))) with
    // g = scipy.ndimage.gaussian_filter1d(scipy.ndimage.median_filter(
    //       scipy.ndimage.median_filter(x, size=(7, 1)), size=(7, 1)), 2.0, axis=0),
    // offsets and scales averaged over both sequences.
    EXPECT_TRUE(Matches(ApplyScaling(scaling, features[i]),
                        ReadFixture("chain" + std::to_string(i) + "_output.csv")))
        << "sequence " << i;
  }
}

TEST(SignalChain, StreamingChainEqualsBatchExactly) {
  const Demo demos[] = {LoadDemo(0), LoadDemo(1)};
  ScalingFitter fitter(ScalingType::kMinMax, 6);
  for (const auto& d : demos) fitter.Add(Features(d.positions));
  const Scaling scaling = fitter.Finish();

  // One set of streaming stages, reused for both sequences (Flush resets).
  StreamingMedian median(3, kMedian);
  StreamingGaussian gaussian(3, kGaussian);
  StreamingDerivative velocity(3);
  for (const auto& d : demos) {
    const TimeSeries& p = d.positions;
    const FrameMatrix expected = ApplyScaling(scaling, Features(p));
    FrameMatrix smooth(p.num_frames(), 3), out(p.num_frames(), 6);
    Eigen::Index smoothed = 0, done = 0;
    std::vector<double> feature(6), scaled(6);
    auto on_velocity = [&](const ConstFramesView& v) {
      for (Eigen::Index i = 0; i < v.rows(); ++i, ++done) {
        for (int c = 0; c < 3; ++c) {
          feature[static_cast<size_t>(c)] = smooth(done, c);
          feature[static_cast<size_t>(c + 3)] = v(i, c);
        }
        ApplyScaling(scaling, feature, scaled);
        for (int c = 0; c < 6; ++c) out(done, c) = scaled[static_cast<size_t>(c)];
      }
    };
    auto on_smooth = [&](const ConstFramesView& g) {
      for (Eigen::Index i = 0; i < g.rows(); ++i, ++smoothed) {
        smooth.row(smoothed) = g.row(i);
        on_velocity(velocity.Push(p.Time(smoothed), {smooth.row(smoothed).data(), 3}));
      }
    };
    auto on_median = [&](const ConstFramesView& m) {
      for (Eigen::Index i = 0; i < m.rows(); ++i) on_smooth(gaussian.Push({m.row(i).data(), 3}));
    };
    for (Eigen::Index t = 0; t < p.num_frames(); ++t) {
      on_median(median.Push({p.frames().row(t).data(), 3}));
    }
    on_median(median.Flush());
    on_smooth(gaussian.Flush());
    on_velocity(velocity.Flush());
    EXPECT_EQ(done, p.num_frames());
    ExpectIdentical(out, expected, "streaming chain");
    EXPECT_EQ(median.latency() + gaussian.latency() + velocity.latency(), 6 + 8 + 1);
  }
}

}  // namespace
}  // namespace apprentice::signal
