// SPDX-License-Identifier: Apache-2.0
#include "apprentice/primitives/vector_quantizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "apprentice/core/error.h"
#include "apprentice/io/json.h"
#include "test_util.h"

namespace apprentice::primitives {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

FrameMatrix Random(Eigen::Index rows, Eigen::Index cols, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  FrameMatrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}

TimeSeries Series(FrameMatrix x) {
  std::vector<Channel> channels;
  for (Eigen::Index c = 0; c < x.cols(); ++c) channels.push_back({"c" + std::to_string(c), ""});
  return TimeSeries::WithRate(std::move(x), std::move(channels), 30.0);
}

// Brute force: the first index of the smallest squared distance.
int32_t Nearest(const FrameMatrix& centers, const Eigen::RowVectorXd& x) {
  int32_t best = 0;
  for (Eigen::Index k = 1; k < centers.rows(); ++k) {
    if ((centers.row(k) - x).squaredNorm() < (centers.row(best) - x).squaredNorm()) {
      best = static_cast<int32_t>(k);
    }
  }
  return best;
}

TEST(VectorQuantizer, QuantizesToTheNearestCentre) {
  const FrameMatrix centers = Random(6, 3, 1);
  const VectorQuantizer q(centers);
  EXPECT_EQ(q.num_symbols(), 6);
  EXPECT_EQ(q.num_channels(), 3);
  const FrameMatrix x = Random(200, 3, 2);
  const std::vector<int32_t> symbols = q.Quantize(x);
  ASSERT_EQ(symbols.size(), 200u);
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    EXPECT_EQ(symbols[static_cast<size_t>(t)], Nearest(centers, x.row(t))) << "frame " << t;
    // The streaming form gives the same symbol.
    EXPECT_EQ(q.Quantize(std::span<const double>(x.row(t).data(), 3)),
              symbols[static_cast<size_t>(t)]);
  }
  EXPECT_EQ(q.Quantize(Series(x)), symbols);
  // Each centre is its own symbol.
  for (Eigen::Index k = 0; k < 6; ++k) {
    EXPECT_EQ(q.Quantize(std::span<const double>(centers.row(k).data(), 3)), k);
  }
}

TEST(VectorQuantizer, TiesGoToTheLowestIndex) {
  const VectorQuantizer q((FrameMatrix(3, 2) << 1, 0, -1, 0, 1, 0).finished());
  const std::vector<double> middle = {0.0, 0.0};  // Equidistant from all three.
  EXPECT_EQ(q.Quantize(middle), 0);
  const std::vector<double> left = {-0.5, 3.0};
  EXPECT_EQ(q.Quantize(left), 1);
  const std::vector<double> right = {0.5, 3.0};  // Centres 0 and 2 coincide.
  EXPECT_EQ(q.Quantize(right), 0);
}

TEST(VectorQuantizer, MissingOrInfiniteValuesGiveTheMissingSymbol) {
  const VectorQuantizer q(Random(4, 2, 3));
  const FrameMatrix x =
      (FrameMatrix(4, 2) << 0.1, 0.2, kNaN, 0.0, 0.3, kInf, -kInf, kNaN).finished();
  const std::vector<int32_t> s = q.Quantize(x);
  EXPECT_GE(s[0], 0);
  EXPECT_EQ(s[1], VectorQuantizer::kMissing);
  EXPECT_EQ(s[2], -1);
  EXPECT_EQ(s[3], -1);
}

TEST(VectorQuantizer, RejectsWrongSizesAndBadCentres) {
  const VectorQuantizer q(Random(2, 3, 1));
  const std::vector<double> two = {0, 0};
  APPRENTICE_EXPECT_THROW_WITH(q.Quantize(two), InvalidArgument,
                               "vector quantizer: expected a frame of 3 values, found 2");
  APPRENTICE_EXPECT_THROW_WITH(q.Quantize(Random(2, 4, 1)), InvalidArgument,
                               "vector quantizer: expected 3 channels, found 4");
  APPRENTICE_EXPECT_THROW_WITH(VectorQuantizer(FrameMatrix(0, 3)), InvalidArgument,
                               "expected at least 1 centre of at least 1 channel, found 0 × 3");
  FrameMatrix bad = Random(2, 2, 1);
  bad(1, 0) = kNaN;
  APPRENTICE_EXPECT_THROW_WITH(VectorQuantizer(std::move(bad)), InvalidArgument,
                               "vector quantizer centre 1 channel 0: expected a finite value");
}

TEST(VectorQuantizer, FitsKMeansOnTheCompleteFrames) {
  // Two sequences with incomplete frames: the fit equals k-means on the
  // complete frames alone, in order.
  FrameMatrix a = Random(40, 2, 7), b = Random(25, 2, 8);
  a(3, 1) = kNaN;
  b(0, 0) = kNaN;
  b(10, 1) = kInf;
  FrameMatrix complete(62, 2);
  Eigen::Index row = 0;
  for (const FrameMatrix* x : {&a, &b}) {
    for (Eigen::Index t = 0; t < x->rows(); ++t) {
      if (x->row(t).allFinite()) complete.row(row++) = x->row(t);
    }
  }
  ASSERT_EQ(row, 62);
  const std::vector<TimeSeries> sequences = {Series(a), Series(b)};
  const signal::KMeansOptions options{.clusters = 4, .seed = 11, .restarts = 2};
  const VectorQuantizer q = FitVectorQuantizer(sequences, options);
  EXPECT_EQ(q.centers(), signal::KMeans(complete, options).centers);
  const std::vector<int32_t> s = q.Quantize(sequences[1]);
  EXPECT_EQ(s[0], VectorQuantizer::kMissing);
  EXPECT_EQ(s[10], VectorQuantizer::kMissing);
}

TEST(VectorQuantizer, FitRejectsInvalidInput) {
  APPRENTICE_EXPECT_THROW_WITH(FitVectorQuantizer({}, {.clusters = 2}), InvalidArgument,
                               "expected at least one training sequence");
  const std::vector<TimeSeries> mixed = {Series(Random(5, 2, 1)), Series(Random(5, 3, 1))};
  APPRENTICE_EXPECT_THROW_WITH(FitVectorQuantizer(mixed, {.clusters = 2}), InvalidArgument,
                               "sequence 1 has 3 channels, expected 2 (as sequence 0)");
  FrameMatrix few = Random(3, 2, 1);
  few(1, 1) = kNaN;
  const std::vector<TimeSeries> short_one = {Series(few)};
  APPRENTICE_EXPECT_THROW_WITH(FitVectorQuantizer(short_one, {.clusters = 3}), InvalidArgument,
                               "2 complete frames for 3 clusters, expected at least as many");
  APPRENTICE_EXPECT_THROW_WITH(FitVectorQuantizer(short_one, {}), InvalidArgument,
                               "k-means clusters");
}

TEST(VectorQuantizer, JsonRoundTripIsExact) {
  const VectorQuantizer q(Random(5, 3, 4));
  const io::Json j = VectorQuantizerToJson(q);
  const VectorQuantizer back =
      VectorQuantizerFromJson(io::ParseJson(io::DumpJson(j), "vq.json").root());
  EXPECT_EQ(back.centers(), q.centers());
}

std::string JsonError(const std::string& text) {
  return apprentice::testing::MessageOf<InputError>(
      [&] { VectorQuantizerFromJson(io::ParseJson(text, "m.json").root()); });
}

TEST(VectorQuantizer, JsonErrorsNameThePointer) {
  EXPECT_THAT(JsonError(R"({"centers": []})"),
              ::testing::HasSubstr("m.json:/centers: expected at least 1 centre"));
  EXPECT_THAT(JsonError(R"({"centers": [[]]})"),
              ::testing::HasSubstr("m.json:/centers/0: expected at least 1 channel"));
  EXPECT_THAT(JsonError(R"({"centers": [[1, 2], [3]]})"),
              ::testing::HasSubstr("m.json:/centers/1"));
  EXPECT_THAT(JsonError(R"({"centers": [[1, 2], [3, "x"]]})"),
              ::testing::HasSubstr("m.json:/centers/1/1"));
  EXPECT_THAT(JsonError(R"({"centers": [[1, 2]], "centres": 1})"), ::testing::HasSubstr("centres"));
  EXPECT_THAT(JsonError(R"({})"), ::testing::HasSubstr("centers"));
}

}  // namespace
}  // namespace apprentice::primitives
