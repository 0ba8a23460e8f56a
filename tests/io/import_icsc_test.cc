// SPDX-License-Identifier: Apache-2.0
// Tests of io/import_icsc.cc on tests/data/icsc (make_fixtures.py) and, when
// present, the real recordings in ../shared/data/icsc_hmm.
#include <filesystem>

#include "apprentice/io/dataset_io.h"
#include "apprentice/io/importers.h"
#include "import_test_util.h"

namespace apprentice::io {
namespace {

using namespace import_test;
using apprentice::testing::InvalidArgumentMessage;

const std::string kIcsc = apprentice::testing::TestDataDir() + "/icsc";
const std::string kReal = kShared + "/icsc_hmm";

std::vector<std::string> ChannelNames(const Dataset& d) {
  std::vector<std::string> names;
  for (const Channel& c : d.streams().front().channels) names.push_back(c.name);
  return names;
}

TEST(ImportIcscTest, Wiping) {
  const Dataset d = ImportIcsc(kIcsc + "/wiping.mat");
  EXPECT_EQ(d.name(), "icsc-wiping");
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[1].id, "wiping_02");
  EXPECT_EQ(d[1].metadata.at("kind"), "wiping");
  EXPECT_EQ(d[1].metadata.at("source"), "wiping.mat");
  EXPECT_EQ(d[1].metadata.at("demonstration"), "2");
  EXPECT_EQ(d[1].metadata.at("name"), "demo_2");
  const TimeSeries& s = d[1].stream("robot");
  ASSERT_EQ(s.num_frames(), 4);
  ASSERT_EQ(s.num_channels(), 26);
  EXPECT_NEAR(*s.rate_hz(), 50.0, 1e-9);  // dt = 0.02 s
  // make_fixtures.py: X(r, f) = k + r/10 + f/100, X_dot = -X(0..5), J(r) = r/2.
  EXPECT_DOUBLE_EQ(s.frames()(3, 12), 2 + 1.2 + 0.03);
  EXPECT_DOUBLE_EQ(s.frames()(3, 13), -(2 + 0.0 + 0.03));
  EXPECT_DOUBLE_EQ(s.frames()(0, 25), 3.0);
  EXPECT_EQ(d.streams().front().channels[10].unit, "N m");
  EXPECT_EQ(d.vocabulary("phase").names(),
            (std::vector<std::string>{"phase1", "phase2", "phase3"}));
  EXPECT_EQ(d[0].FindLabels("phase")->labels(), (std::vector<int32_t>{0, 0, 1, 1, 2, 2}));
}

TEST(ImportIcscTest, WipingSeed004Channels) {
  const Dataset d = ImportIcsc(kIcsc + "/wiping.mat", {.seed004_channels = true});
  EXPECT_EQ(ChannelNames(d), IcscSeed004Channels());
  const TimeSeries& s = d[0].stream("robot");
  ASSERT_EQ(s.num_channels(), 12);
  // Seed 004: X rows 1-3, X_dot rows 4-6, X rows 8-13 (1-based).
  EXPECT_DOUBLE_EQ(s.frames()(5, 2), 1 + 0.2 + 0.05);
  EXPECT_DOUBLE_EQ(s.frames()(5, 3), -(1 + 0.3 + 0.05));
  EXPECT_DOUBLE_EQ(s.frames()(5, 6), 1 + 0.7 + 0.05);
  EXPECT_DOUBLE_EQ(s.frames()(5, 11), 1 + 1.2 + 0.05);
  EXPECT_NE(InvalidArgumentMessage([&] {
              ImportIcsc(kIcsc + "/grating.mat", {.seed004_channels = true});
            }).find("wiping"),
            std::string::npos);
}

TEST(ImportIcscTest, WipingWithoutLabels) {
  const Dataset d = ImportIcsc(kIcsc + "/wiping_nolabels.mat", {.kind = IcscKind::kWiping});
  ASSERT_EQ(d.size(), 1u);
  EXPECT_TRUE(d.vocabularies().empty());
  EXPECT_EQ(d[0].FindLabels("phase"), nullptr);
}

TEST(ImportIcscTest, GratingAndPeeling) {
  const Dataset g = ImportIcsc(kIcsc + "/grating.mat", {.rate_hz = 50.0});
  EXPECT_EQ(g.name(), "icsc-grating");
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(ChannelNames(g), (std::vector<std::string>{"pos_x", "pos_y", "pos_z", "quat_x",
                                                       "quat_y", "quat_z", "quat_w"}));
  const TimeSeries& gs = g[1].stream("robot");
  EXPECT_EQ(*gs.rate_hz(), 50.0);
  ASSERT_EQ(gs.num_frames(), 3);
  EXPECT_DOUBLE_EQ(gs.frames()(2, 6), 2 + 0.6 + 0.02);  // frames are rows (T x 7)

  const Dataset p = ImportIcsc(kIcsc + "/peeling.mat");
  EXPECT_EQ(p.name(), "icsc-peeling");
  const TimeSeries& ps = p[0].stream("robot");
  EXPECT_EQ(*ps.rate_hz(), kIcscDefaultRateHz);
  ASSERT_EQ(ps.num_channels(), 26);
  EXPECT_EQ(p.streams().front().channels[13].name, "passive_pos_x");
  EXPECT_DOUBLE_EQ(ps.frames()(6, 25), 25 + 0.006);      // frames are columns (26 x T)
  EXPECT_EQ(p[0].FindLabels("phase")->num_frames(), 7);  // labels as a 1 x T row
}

TEST(ImportIcscTest, KindOption) {
  EXPECT_EQ(ParseIcscKind("Peeling"), IcscKind::kPeeling);
  EXPECT_NE(InvalidArgumentMessage([] { ParseIcscKind("rolling"); }).find("rolling"),
            std::string::npos);
  const std::string m =
      InputErrorOf([] { ImportIcsc(kIcsc + "/grating.mat", {.kind = IcscKind::kWiping}); });
  EXPECT_NE(m.find("expected a variable proc_data (wiping data), found Data, True_states"),
            std::string::npos)
      << m;
}

// Every hostile fixture: exit-3 error naming the file and what was wrong,
// with nothing printed by libmatio.
TEST(ImportIcscTest, HostileFilesAreInputErrors) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"not_mat.mat", "expected a MAT v5 file"},
      {"v73.mat", "found MAT v7.3 (HDF5)"},
      {"missing.mat",
       "expected a variable proc_data (wiping), Data (grating) or Data_noObj "
       "(peeling), found something_else"},
      {"wrong_class.mat", "variable proc_data: expected a 1xN cell array, found 1x2 double"},
      {"wrong_shape.mat", "variable Data{1}: expected Tx7 numbers, found 5x6 double"},
      {"label_length.mat",
       "variable True_states{1}: expected 5 labels as a vector (the frames "
       "of Data{1}), found 4x1 uint8"},
      {"nan.mat", "variable Data{1}: expected finite numbers, found nan at row 3, column 2"},
      {"inf.mat", "variable Data_noObj{1}: expected finite numbers, found inf at row 26, column 4"},
      {"bad_label.mat", "expected a phase 1-255, found 0 at row 2, column 1"},
      {"bomb.mat",
       "variable \"Data\": expected at most 16777216 elements, found dimensions "
       "20000x20000"},
      {"nested_bomb.mat",
       "variable Data{1}: expected at most 16777216 elements, found dimensions "
       "20000x20000"},
      {"short_data.mat", "variable Data{1}: expected 21 values (3x7), found 16 bytes"},
      {"many_cells.mat", "expected at most 10000 cells, found dimensions 100000x100"},
      {"char_bytes.mat", "variable \"name\": expected 6 values (1x6), found 637534214 bytes"},
      {"sparse.mat", "expected a cell, struct, char or numeric array, found MAT class 5"},
      {"absurd_dims.mat", "expected non-negative dimensions, found 3x-7"},
      {"truncated.mat", "variable 2: expected 78 bytes"},
      {"corrupt_start.mat", "variable 1: expected zlib-compressed data"},
      {"corrupt.mat",
       "variable 1: expected zlib-compressed data, found data that does not "
       "inflate (incorrect data check)"},
  };
  for (const auto& [file, expected] : cases) {
    ::testing::internal::CaptureStderr();
    const std::string path = kIcsc + "/" + file;  // clang 14 cannot capture a binding
    const std::string m = InputErrorOf([&] { ImportIcsc(path); });
    EXPECT_EQ(::testing::internal::GetCapturedStderr(), "") << file;
    EXPECT_NE(m.find(kIcsc + "/" + file), std::string::npos) << m;
    EXPECT_NE(m.find(expected), std::string::npos) << file << ": " << m;
  }
}

TEST(ImportIcscTest, WritesAndReadsBack) {
  TempDir tmp;
  const Dataset d = ImportIcsc(kIcsc + "/wiping.mat");
  SaveDatasetFolder(d, tmp / "w");
  const Dataset back = LoadDataset(tmp / "w");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_NEAR(*back[1].primary_stream().rate_hz(), 50.0, 1e-9);
  EXPECT_EQ(back[0].FindLabels("phase")->labels(), d[0].FindLabels("phase")->labels());
}

// The real recordings: sizes as docs/formats.md section 12.4 reports them.
TEST(ImportIcscTest, RealRecordings) {
  if (!fs::exists(kReal + "/circular_wiping_dataset.mat")) GTEST_SKIP() << kReal << " is absent";
  struct Expected {
    std::string file;
    size_t demos;
    int64_t frames;
    size_t channels;
    int32_t phases;
  };
  for (const Expected& e :
       std::vector<Expected>{{"circular_wiping_dataset.mat", 4, 4911, 26, 3},
                             {"demos_fender_processed_data.mat", 3, 6617, 26, 0},
                             {"demos_rim_processed_data.mat", 6, 10920, 26, 0},
                             {"CarrotGrating_robot.mat", 12, 34587, 7, 3},
                             {"CarrotGrating_grater.mat", 12, 34587, 7, 3},
                             {"proc-data-noObj.mat", 2, 21153, 26, 5}}) {
    const Dataset d = ImportIcsc(kReal + "/" + e.file);
    int64_t frames = 0;
    for (const Demonstration& demo : d.demonstrations())
      frames += demo.primary_stream().num_frames();
    EXPECT_EQ(d.size(), e.demos) << e.file;
    EXPECT_EQ(frames, e.frames) << e.file;
    EXPECT_EQ(d.streams().front().channels.size(), e.channels) << e.file;
    EXPECT_EQ(e.phases == 0 ? 0 : d.vocabulary("phase").size(), e.phases) << e.file;
  }
}

}  // namespace
}  // namespace apprentice::io
