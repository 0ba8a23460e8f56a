// SPDX-License-Identifier: Apache-2.0
// Tests of io/import_ts.cc: parsing, located errors, several files in one
// dataset, random files read back exactly, and the real files where present.
#include "apprentice/io/importers.h"

#include <omp.h>

#include <bit>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "import_test_util.h"

namespace apprentice::io {
namespace {

using namespace import_test;

// --- .ts --------------------------------------------------------------------

const std::string kTsHeader =
    "@problemName P\n@timeStamps false\n@missing false\n@univariate false\n@dimensions 2\n"
    "@equalLength true\n@seriesLength 2\n@classLabel true a b\n@data\n";

TEST(ImportersTest, ParsesTs) {
  TsFile ts = ParseTs("# comment\n" + kTsHeader + "1,2:3,4:a\n\n 5 , 6:7,8: b\n", "p.ts");
  EXPECT_EQ(ts.problem_name, "P");
  EXPECT_EQ(ts.dimensions, 2);
  ASSERT_EQ(ts.cases.size(), 2u);
  EXPECT_EQ(ts.cases[0].values.rows(), 2);
  EXPECT_EQ(ts.cases[0].values(1, 0), 2.0);  // dim_0 at frame 1
  EXPECT_EQ(ts.cases[0].values(0, 1), 3.0);  // dim_1 at frame 0
  EXPECT_EQ(ts.cases[1].label, "b");
  EXPECT_EQ(ts.cases[1].values(0, 0), 5.0);
}

TEST(ImportersTest, ParsesUnivariateTsWithMissingValues) {
  TsFile ts = ParseTs(ReadInputFile(kImport + "/ts/uneven.ts"), "uneven.ts");
  EXPECT_EQ(ts.dimensions, 1);
  ASSERT_EQ(ts.cases.size(), 2u);
  EXPECT_EQ(ts.cases[0].values.rows(), 3);
  EXPECT_TRUE(std::isnan(ts.cases[0].values(1, 0)));
  EXPECT_EQ(ts.cases[1].values.rows(), 2);
  EXPECT_EQ(ts.cases[1].label, "2");
}

TEST(ImportersTest, TsErrorsAreLocated) {
  auto parse = [](const std::string& text) { return InputErrorOf([&] { ParseTs(text, "p.ts"); }); };
  EXPECT_THAT(parse("@problemName P\n@univariate true\n@timeStamps false\n"),
              ::testing::HasSubstr("p.ts:3:1: expected @timeStamps before @univariate"));
  EXPECT_THAT(parse("@problemName P\n@timeStamps true\n"),
              ::testing::HasSubstr("p.ts:2:13: expected @timeStamps false: time-stamped .ts files "
                                   "are not supported"));
  EXPECT_THAT(parse("@problemName P\n@problemName Q\n"),
              ::testing::HasSubstr("p.ts:2:1: expected each tag once, found a second @problemName "
                                   "(first on line 1)"));
  EXPECT_THAT(parse("@problemName P\n@colour red\n"),
              ::testing::HasSubstr("p.ts:2:1: expected one of the tags @problemName"));
  EXPECT_THAT(parse("@problemName P\n@timeStamps false\n@univariate true\n@data\n1,2:1\n"),
              ::testing::HasSubstr("p.ts:4:1: expected @classLabel before @data"));
  EXPECT_THAT(parse("@problemName P\n@timeStamps maybe\n"),
              ::testing::HasSubstr("p.ts:2:13: expected true or false after @timeStamps"));
  EXPECT_THAT(parse("@problemName a/b\n"),
              ::testing::HasSubstr("p.ts:1:15: expected a problem name of letters"));
  EXPECT_THAT(parse("1,2:a\n"), ::testing::HasSubstr("p.ts:1:1: expected a header tag"));
  EXPECT_THAT(parse(kTsHeader + "1,2:3,4:c\n"),
              ::testing::HasSubstr("p.ts:10:9: expected a class label declared by @classLabel (a, "
                                   "b), found \"c\""));
  EXPECT_THAT(parse(kTsHeader + "1,2:a\n"),
              ::testing::HasSubstr("p.ts:10:6: expected 2 channels and the class label separated "
                                   "by ':', found 1 channel"));
  EXPECT_THAT(parse(kTsHeader + "1,2:3,4:5,6:a\n"),
              ::testing::HasSubstr("p.ts:10:9: expected 2 channels and the class label separated "
                                   "by ':', found 3 channels"));
  EXPECT_THAT(parse(kTsHeader + "1,x:3,4:a\n"),
              ::testing::HasSubstr("p.ts:10:3: expected a finite number in dim_0, found \"x\""));
  EXPECT_THAT(parse(kTsHeader + "1,,:3,4:a\n"),
              ::testing::HasSubstr("p.ts:10:3: expected a finite number in dim_0, found an empty "
                                   "value"));
  EXPECT_THAT(parse(kTsHeader + "1,?:3,4:a\n"),
              ::testing::HasSubstr("p.ts:10:3: expected a number, found \"?\" (the header declares "
                                   "@missing false)"));
  EXPECT_THAT(parse(kTsHeader + "1,2:3:a\n"),
              ::testing::HasSubstr("p.ts:10:5: expected 2 values in dim_1 (as many as in dim_0), "
                                   "found 1"));
  EXPECT_THAT(parse(kTsHeader + "1,2,3:3,4,5:a\n"),
              ::testing::HasSubstr("p.ts:10:1: expected 2 values per channel (@seriesLength), "
                                   "found 3"));
  EXPECT_THAT(parse(kTsHeader), ::testing::HasSubstr("expected at least one case after @data"));
  EXPECT_THAT(parse("@problemName P\n@timeStamps false\n@univariate true\n@dimensions 2\n"),
              ::testing::HasSubstr("expected @data after the header"));
  EXPECT_THAT(parse("@problemName P\n@timeStamps false\n@univariate true\n@dimensions 2\n"
                    "@classLabel true a\n@data\n1:a\n"),
              ::testing::HasSubstr("p.ts:4:1: expected @dimensions 1 with @univariate true"));
  EXPECT_THAT(parse("@problemName P\n@timeStamps false\n@univariate true\n@classLabel false\n"),
              ::testing::HasSubstr("p.ts:4:13: expected @classLabel true"));
  EXPECT_THAT(parse("@problemName P\n@timeStamps false\n@univariate true\n@classLabel true a a\n"),
              ::testing::HasSubstr("p.ts:4:20: expected distinct class labels"));
}

TEST(ImportersTest, TsSplitNamesComeFromTheFileName) {
  EXPECT_EQ(TsSplitName("/x/GunPoint_TRAIN.ts"), "train");
  EXPECT_EQ(TsSplitName("GunPoint_TEST.ts.gz"), "test");
  EXPECT_EQ(TsSplitName("dir/extra.ts"), "extra");
}

TEST(ImportersTest, ImportsSeveralTsFilesIntoOneDataset) {
  const std::vector<std::string> files = {kImport + "/ts/Tiny_TRAIN.ts",
                                          kImport + "/ts/Tiny_TEST.ts"};
  Dataset d = ImportTs(files, {.rate_hz = 10.0});
  EXPECT_EQ(d.name(), "Tiny");
  ASSERT_EQ(d.size(), 5u);
  EXPECT_EQ(d[0].id, "Tiny_train_0001");
  EXPECT_EQ(d[3].id, "Tiny_test_0001");
  EXPECT_EQ(d[3].metadata.at("split"), "test");
  EXPECT_EQ(d[1].metadata.at("class"), "down");
  EXPECT_TRUE(d[0].subject.empty());
  EXPECT_TRUE(d.vocabularies().empty());
  const TimeSeries& s = d[2].stream("series");
  EXPECT_EQ(s.channels(), (std::vector<Channel>{{"dim_0", ""}, {"dim_1", ""}}));
  EXPECT_EQ(s.rate_hz(), 10.0);
  EXPECT_EQ(s.frames()(2, 1), 200.0);  // "2E2", last value of dim_1
  EXPECT_EQ(s.frames()(0, 1), -1e-3);
  // MakeFolds stratifies kfold by metadata "class": each fold gets one "down".
  auto folds = MakeFolds(d, "kfold:2");
  ASSERT_EQ(folds.size(), 2u);
}

TEST(ImportersTest, TsFilesMustAgree) {
  TempDir tmp;
  tmp.Write("Other_TEST.ts",
            "@problemName Other\n@timeStamps false\n@univariate true\n@classLabel true up down\n"
            "@data\n1,2,3:up\n");
  const std::vector<std::string> files = {kImport + "/ts/Tiny_TRAIN.ts", tmp / "Other_TEST.ts"};
  const std::string m = InputErrorOf([&] { ImportTs(files); });
  EXPECT_THAT(m, ::testing::HasSubstr("Other_TEST.ts: expected @problemName Tiny"));
  EXPECT_THAT(m, ::testing::HasSubstr("(and 1 more)"));  // the dimensions
  const std::vector<std::string> twice = {kImport + "/ts/Tiny_TRAIN.ts",
                                          kImport + "/ts/Tiny_TRAIN.ts"};
  EXPECT_THAT(InputErrorOf([&] { ImportTs(twice); }),
              ::testing::HasSubstr("expected one file per split, found split \"train\" also in"));
  EXPECT_THAT(testing::InvalidArgumentMessage([&] { ImportTs(files, {.rate_hz = 0}); }),
              ::testing::HasSubstr("expected a positive rate"));
}

// --- Properties: random files read back exactly -----------------------------

TEST(ImportersTest, RandomTsFilesReadBackExactly) {
  uint64_t state = 7;
  for (int round = 0; round < 40; ++round) {
    const int64_t d = 1 + static_cast<int64_t>(SplitMix64(state) % 4);
    const int cases = 1 + static_cast<int>(SplitMix64(state) % 4);
    std::string text = fmt::format(
        "@problemName R\n@timeStamps false\n@missing true\n@univariate {}\n@equalLength false\n"
        "@classLabel true a b\n@data\n",
        d == 1 ? "true" : "false");
    std::vector<FrameMatrix> expected;
    for (int c = 0; c < cases; ++c) {
      const int64_t t = 1 + static_cast<int64_t>(SplitMix64(state) % 6);
      FrameMatrix m(t, d);
      std::string line;
      for (int64_t k = 0; k < d; ++k) {
        for (int64_t f = 0; f < t; ++f) {
          const uint64_t r = SplitMix64(state);
          // Doubles from raw bits (finite ones), written in the shortest exact form.
          double v = std::bit_cast<double>(r);
          if (!std::isfinite(v)) v = -0.0;
          const bool missing = r % 11 == 0;
          m(f, k) = missing ? std::nan("") : v;
          line += (f == 0 ? "" : ",") + (missing ? std::string("?") : fmt::format("{}", v));
        }
        line += ":";
      }
      text += line + (c % 2 == 0 ? "a" : "b") + "\n";
      expected.push_back(std::move(m));
    }
    TsFile ts = ParseTs(text, "r.ts");
    ASSERT_EQ(ts.cases.size(), expected.size());
    for (size_t c = 0; c < expected.size(); ++c) {
      ASSERT_EQ(ts.cases[c].values.rows(), expected[c].rows());
      for (Eigen::Index i = 0; i < expected[c].size(); ++i) {
        const double a = ts.cases[c].values.data()[i], b = expected[c].data()[i];
        EXPECT_TRUE((std::isnan(a) && std::isnan(b)) || a == b) << a << " vs " << b;
      }
    }
  }
}

TEST(ImportersTest, RealTsAndLibrasCountsMatchSourceMd) {
  const std::string gun = kShared + "/ucr_gunpoint";
  const std::string basic = kShared + "/uea_basicmotions";
  const std::string libras = kShared + "/uci_libras/movement_libras_clean.data";
  if (!fs::exists(gun) || !fs::exists(basic) || !fs::exists(libras)) {
    GTEST_SKIP() << kShared << " is absent";
  }
  // SOURCE.md: GunPoint TRAIN 50, TEST 150, 150 samples; BasicMotions 40 + 40, 6 x 100;
  // Libras 360 rows, 24 per class.
  const std::vector<std::string> g = {gun + "/GunPoint_TRAIN.ts", gun + "/GunPoint_TEST.ts"};
  Dataset gp = ImportTs(g);
  EXPECT_EQ(gp.size(), 200u);
  EXPECT_EQ(gp[0].primary_stream().num_frames(), 150);
  const std::vector<std::string> b = {basic + "/BasicMotions_TRAIN.ts",
                                      basic + "/BasicMotions_TEST.ts"};
  Dataset bm = ImportTs(b);
  EXPECT_EQ(bm.size(), 80u);
  EXPECT_EQ(bm[0].primary_stream().num_channels(), 6);
  EXPECT_EQ(bm[0].primary_stream().num_frames(), 100);
  Dataset l = ImportLibras(libras);
  ASSERT_EQ(l.size(), 360u);
  std::map<std::string, int> per_class;
  for (const Demonstration& d : l.demonstrations()) ++per_class[d.metadata.at("class")];
  EXPECT_EQ(per_class.size(), 15u);
  for (const auto& [c, n] : per_class) EXPECT_EQ(n, 24) << c;
}

}  // namespace
}  // namespace apprentice::io
