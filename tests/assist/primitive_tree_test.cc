// SPDX-License-Identifier: Apache-2.0
// Tests of src/assist/primitive_model.cc and primitive_tree.cc: the encoding
// of a segment (states ordered in time, a generalized output close to the
// signal), the symmetric KL rate (0 for identical models, symmetric, growing
// with separation), and the validation of inputs.
#include "apprentice/assist/primitive_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "apprentice/core/error.h"

namespace apprentice::assist {
namespace {

ConstFramesView View(const FrameMatrix& x) { return {x.data(), x.rows(), x.cols()}; }

// `phases` constant levels of `frames_per_phase` frames each in D dimensions
// (phase p, dimension d at level (p + 1) * (d + 1) * step) plus Gaussian noise.
FrameMatrix Phases(int phases, int frames_per_phase, int d, double step, double noise,
                   uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, noise);
  FrameMatrix x(phases * frames_per_phase, d);
  for (int t = 0; t < x.rows(); ++t) {
    const int p = t / frames_per_phase;
    for (int j = 0; j < d; ++j) x(t, j) = (p + 1) * (j + 1) * step + z(rng);
  }
  return x;
}

// Motion `kind` (0, 1, 2, ...): 40 frames of 12-D, each channel a sine of its
// own phase and frequency per kind, plus noise of standard deviation 0.05.
FrameMatrix Motion(int kind, uint64_t seed, int frames = 40) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, 0.05);
  FrameMatrix x(frames, 12);
  for (int t = 0; t < frames; ++t) {
    const double s = static_cast<double>(t) / (frames - 1);
    for (int j = 0; j < 12; ++j) {
      x(t, j) = std::sin(2.0 * M_PI * (s * (1 + kind) + 0.3 * j + 0.7 * kind)) + z(rng);
    }
  }
  return x;
}

PrimitiveModel EncodeOne(const FrameMatrix& x, const EncodeOptions& o = {}) {
  const ConstFramesView v = View(x);
  return EncodePrimitive(std::span(&v, 1), o);
}

TEST(EncodePrimitive, StatesOrderedInTimeAndGeneralizedOutputFollowsTheSignal) {
  const FrameMatrix x = Phases(5, 30, 3, 1.0, 0.05, 1);
  const PrimitiveModel m = EncodeOne(x);
  ASSERT_EQ(m.hmm.num_states(), 15);
  ASSERT_EQ(m.joint.means.size(), 15u);
  for (size_t i = 1; i < m.joint.means.size(); ++i) {
    EXPECT_GT(m.joint.means[i](0), m.joint.means[i - 1](0)) << "state " << i;
  }
  EXPECT_DOUBLE_EQ(m.duration, 150.0);
  ASSERT_EQ(m.generalized.rows(), 150);
  ASSERT_EQ(m.generalized.cols(), 3);
  // Away from the phase boundaries (where GMR blends two levels) the output
  // is the phase's level, within a tenth of the jump between phases.
  const FrameMatrix clean = Phases(5, 30, 3, 1.0, 0.0, 1);
  for (int t = 0; t < 150; ++t) {
    if (t % 30 < 8 || t % 30 >= 22) continue;
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(m.generalized(t, j), clean(t, j), 0.1 * (j + 1)) << t;
  }
}

TEST(EncodePrimitive, ShortSequenceGetsFewerStatesAndMeanDuration) {
  const FrameMatrix a = Motion(0, 1, 9), b = Motion(0, 2, 12);
  const std::vector<ConstFramesView> views{View(a), View(b)};
  const PrimitiveModel m = EncodePrimitive(views);
  EXPECT_EQ(m.hmm.num_states(), 9);
  EXPECT_DOUBLE_EQ(m.duration, 10.5);
  EXPECT_EQ(m.generalized.rows(), 11);  // round(10.5) = 11
}

TEST(EncodePrimitive, IsDeterministic) {
  const FrameMatrix x = Motion(1, 3);
  const PrimitiveModel a = EncodeOne(x), b = EncodeOne(x);
  EXPECT_EQ(a.hmm.emission().means(), b.hmm.emission().means());
  EXPECT_EQ(a.generalized, b.generalized);
}

TEST(EncodePrimitive, BadInputThrowsNamingTheMember) {
  const auto message = [](auto&& f) {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message([] { EncodePrimitive({}); }).find("sequences"), std::string::npos);
  FrameMatrix a = Motion(0, 1), b(10, 3);
  b.setZero();
  const std::vector<ConstFramesView> mixed{View(a), View(b)};
  EXPECT_NE(message([&] { EncodePrimitive(mixed); }).find("sequences[1]"), std::string::npos);
  a(3, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message([&] { EncodeOne(a); }).find("sequences[0]"), std::string::npos);
  EXPECT_NE(message([&] { EncodeOne(b, {.states = 0}); }).find("options.states"),
            std::string::npos);
  const PrimitiveModel m3 = EncodeOne(b);
  const PrimitiveModel m12 = EncodeOne(Motion(0, 1));
  EXPECT_NE(message([&] { SymmetricKl(m3, m12); }).find("dimensions"), std::string::npos);
  EXPECT_NE(message([&] { SymmetricKl(m12, m12, {.samples = 0}); }).find("options.samples"),
            std::string::npos);
}

TEST(SymmetricKl, ZeroForIdenticalModelsAndExactlySymmetric) {
  const PrimitiveModel a = EncodeOne(Motion(0, 1)), b = EncodeOne(Motion(1, 2));
  const PrimitiveModel a_again = EncodeOne(Motion(0, 1));
  EXPECT_EQ(SymmetricKl(a, a), 0.0);
  EXPECT_EQ(SymmetricKl(a, a_again), 0.0);
  const double ab = SymmetricKl(a, b), ba = SymmetricKl(b, a);
  EXPECT_EQ(ab, ba);
  EXPECT_GT(ab, 0.0);
  // Another seed and length: still symmetric.
  const KlOptions o{.samples = 3, .length = 25, .seed = 99};
  EXPECT_EQ(SymmetricKl(a, b, o), SymmetricKl(b, a, o));
}

TEST(SymmetricKl, GrowsAsTheMeansSeparate) {
  // The same noisy phases shifted by a growing offset in every dimension.
  const FrameMatrix base = Phases(3, 20, 2, 1.0, 0.1, 5);
  const PrimitiveModel a = EncodeOne(base);
  double previous = -1.0;
  for (const double shift : {0.0, 0.1, 0.3, 1.0}) {
    FrameMatrix other = Phases(3, 20, 2, 1.0, 0.1, 6);
    other.array() += shift;
    const double kl = SymmetricKl(a, EncodeOne(other));
    EXPECT_GT(kl, previous) << "shift " << shift;
    EXPECT_GE(kl, 0.0);
    previous = kl;
  }
}

}  // namespace
}  // namespace apprentice::assist
