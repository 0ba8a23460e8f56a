// SPDX-License-Identifier: Apache-2.0
// Tests of io/import_jigsaws.cc: names, kinematics, transcriptions, meta files,
// whole trees in both layouts, and the real files where present.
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

// A row of 76 numbers, blank- or comma-separated.
std::string Row(char separator, double base = 0.0) {
  std::string out;
  for (int c = 0; c < kJigsawsChannels; ++c) {
    out += (c == 0 ? "" : std::string(1, separator)) + fmt::format("{}", base + c);
  }
  return out;
}

std::string CsvHeader() {
  std::string out;
  for (const Channel& c : JigsawsChannels()) out += (out.empty() ? "" : ",") + c.name;
  return out;
}

// Copies a fixture tree into a temp folder so that a test can break one file.
void CopyTree(const std::string& from, const fs::path& to) {
  fs::copy(from, to, fs::copy_options::recursive);
}

// --- JIGSAWS names and columns ----------------------------------------------

TEST(ImportersTest, JigsawsChannelsFollowTheReleaseOrder) {
  std::vector<Channel> c = JigsawsChannels();
  ASSERT_EQ(c.size(), 76u);
  // JIGSAWS readme: columns 1-3 master left position, 39 slave left x,
  // 57 slave left gripper, 76 slave right gripper.
  EXPECT_EQ(c[0], (Channel{"master_left_pos_x", "m"}));
  EXPECT_EQ(c[3], (Channel{"master_left_rot_r11", "1"}));
  EXPECT_EQ(c[12], (Channel{"master_left_lin_vel_x", "m/s"}));
  EXPECT_EQ(c[15], (Channel{"master_left_rot_vel_x", "rad/s"}));
  EXPECT_EQ(c[38], (Channel{"slave_left_pos_x", "m"}));
  EXPECT_EQ(c[56], (Channel{"slave_left_gripper_angle", "rad"}));
  EXPECT_EQ(c[75], (Channel{"slave_right_gripper_angle", "rad"}));
}

TEST(ImportersTest, TaskNamesAreCaseAndUnderscoreInsensitive) {
  EXPECT_EQ(JigsawsTaskName("knot_tying"), "Knot_Tying");
  EXPECT_EQ(JigsawsTaskName("Knot_Tying"), "Knot_Tying");
  EXPECT_EQ(JigsawsTaskName("NEEDLEPASSING"), "Needle_Passing");
  EXPECT_EQ(JigsawsTaskName("suturing"), "Suturing");
  EXPECT_THAT(testing::InvalidArgumentMessage([] { JigsawsTaskName("knot-tying"); }),
              ::testing::HasSubstr("expected knot_tying, needle_passing or suturing"));
}

// --- JIGSAWS kinematics -----------------------------------------------------

TEST(ImportersTest, ParsesWhitespaceKinematics) {
  const std::string text = "   " + Row(' ') + "\n\t" + Row('\t', 100) + "  \r\n\n";
  TimeSeries ts = ParseJigsawsKinematics(text, "k.txt", JigsawsKinematicsFormat::kWhitespace);
  ASSERT_EQ(ts.num_frames(), 2);
  ASSERT_EQ(ts.num_channels(), 76);
  EXPECT_EQ(ts.rate_hz(), 30.0);
  EXPECT_EQ(ts.frames()(0, 75), 75.0);
  EXPECT_EQ(ts.frames()(1, 0), 100.0);
}

TEST(ImportersTest, WhitespaceKinematicsErrorsAreLocated) {
  auto parse = [](const std::string& text) {
    return InputErrorOf(
        [&] { ParseJigsawsKinematics(text, "k.txt", JigsawsKinematicsFormat::kWhitespace); });
  };
  // 75 numbers "0".."74" written with single blanks: the line ends at column
  // 10 + 65 * 2 + 74 + 1 = 215 (10 one-digit, 65 two-digit values, 74 blanks).
  std::string short_row = Row(' ');
  short_row.resize(short_row.rfind(' '));
  EXPECT_THAT(parse(short_row + "\n"),
              ::testing::HasSubstr("k.txt:1:215: expected 76 blank-separated numbers, found 75"));
  EXPECT_THAT(parse(Row(' ') + " 9\n"),
              ::testing::HasSubstr("k.txt:1:219: expected 76 blank-separated numbers, found 77"));
  std::string bad = Row(' ');
  bad.replace(0, 1, "x");
  EXPECT_THAT(parse(Row(' ') + "\n" + bad + "\n"),
              ::testing::HasSubstr("k.txt:2:1: expected a finite number, found \"x\""));
  EXPECT_THAT(parse("nan " + Row(' ').substr(2) + "\n"),
              ::testing::HasSubstr("k.txt:1:1: expected a finite number, found \"nan\""));
  EXPECT_THAT(parse(Row(' ') + "\n\n" + Row(' ') + "\n"),
              ::testing::HasSubstr("k.txt:2:1: expected a row of 76 numbers, found an empty line"));
  EXPECT_THAT(parse(""),
              ::testing::HasSubstr("k.txt:1:1: expected rows of 76 numbers, found none"));
}

TEST(ImportersTest, ParsesCsvKinematicsWithTheReleaseHeader) {
  std::string header = CsvHeader();
  for (char& c : header) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  TimeSeries ts = ParseJigsawsKinematics(header + "\n" + Row(',') + "\n", "k.csv",
                                         JigsawsKinematicsFormat::kCsv);
  EXPECT_EQ(ts.num_frames(), 1);
  EXPECT_EQ(ts.channels(), JigsawsChannels());
}

TEST(ImportersTest, CsvKinematicsErrorsAreLocated) {
  auto parse = [](const std::string& text) {
    return InputErrorOf(
        [&] { ParseJigsawsKinematics(text, "k.csv", JigsawsKinematicsFormat::kCsv); });
  };
  std::string swapped = CsvHeader();
  swapped.replace(0, std::string("master_left_pos_x").size(), "master_left_pos_q");
  EXPECT_THAT(parse(swapped + "\n" + Row(',') + "\n"),
              ::testing::HasSubstr("k.csv:1:1: expected the column master_left_pos_x (any case), "
                                   "found \"master_left_pos_q\""));
  const std::string header = CsvHeader();
  const std::string short_header = header.substr(0, header.rfind(','));
  EXPECT_THAT(parse(short_header + "\n"),
              ::testing::HasSubstr(fmt::format("k.csv:1:{}: expected 76 JIGSAWS columns, found 75",
                                               short_header.size() + 1)));
  EXPECT_THAT(parse(header + "\n"),
              ::testing::HasSubstr("k.csv:2:1: expected at least one frame after the header"));
  // A bad number: csv.cc's message, at the field's column (column 1 of row 2).
  std::string bad = Row(',');
  bad.replace(0, 1, "abc");
  EXPECT_THAT(parse(header + "\n" + bad + "\n"), ::testing::HasSubstr("k.csv:2:1:"));
}

// --- JIGSAWS transcriptions -------------------------------------------------

TEST(ImportersTest, ParsesTranscriptions) {
  auto s = ParseJigsawsTranscription("45 85 G12 \n86 185 G13\r\n\n186 200 G1\n", "t.txt", 200);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].first, 45);
  EXPECT_EQ(s[0].last, 85);
  EXPECT_EQ(s[0].gesture, 12);
  EXPECT_EQ(s[2].gesture, 1);
  EXPECT_EQ(s[2].last, 200);
}

TEST(ImportersTest, TranscriptionErrorsAreLocated) {
  auto parse = [](const std::string& text) {
    return InputErrorOf([&] { ParseJigsawsTranscription(text, "t.txt", 100); });
  };
  EXPECT_THAT(parse("1 10 G1\n5 20 G2\n"),
              ::testing::HasSubstr("t.txt:2:1: expected a start after the previous segment's end "
                                   "10 (segments in order, without overlap), found 5"));
  EXPECT_THAT(parse("1 10 G1\n11 101 G2\n"),
              ::testing::HasSubstr("t.txt:2:4: expected an end frame ≤ 100 (the kinematics' frame "
                                   "count), found 101"));
  EXPECT_THAT(
      parse("10 9 G1\n"),
      ::testing::HasSubstr("t.txt:1:4: expected the end frame as an integer ≥ the start 10"));
  EXPECT_THAT(parse("0 9 G1\n"), ::testing::HasSubstr("t.txt:1:1: expected the start frame"));
  EXPECT_THAT(parse("1 9 X1\n"),
              ::testing::HasSubstr("t.txt:1:5: expected a gesture label G<number>, found \"X1\""));
  EXPECT_THAT(parse("1 9 G01\n"), ::testing::HasSubstr("t.txt:1:5: expected a gesture label"));
  EXPECT_THAT(parse("1 9\n"),
              ::testing::HasSubstr("t.txt:1:4: expected 3 fields (start end Gk), found 2"));
  EXPECT_THAT(parse("1 9 G1 x\n"),
              ::testing::HasSubstr("t.txt:1:8: expected 3 fields (start end Gk), found 4"));
}

// --- JIGSAWS meta -----------------------------------------------------------

TEST(ImportersTest, ParsesMetaFiles) {
  auto m = ParseJigsawsMeta("Knot_Tying_B001\t\tN\t13\t\t2\t2\t2\t2\t2\t3\r\n", "m.txt");
  ASSERT_EQ(m.size(), 1u);
  const JigsawsMeta& b = m.at("Knot_Tying_B001");
  EXPECT_EQ(b.skill_level, "N");
  EXPECT_EQ(b.grs, 13);
  EXPECT_EQ(b.grs_items, (std::vector<int32_t>{2, 2, 2, 2, 2, 3}));
}

TEST(ImportersTest, MetaErrorsAreLocated) {
  auto parse = [](const std::string& text) {
    return InputErrorOf([&] { ParseJigsawsMeta(text, "m.txt"); });
  };
  EXPECT_THAT(parse("T_B001 X 13 2 2 2 2 2 3\n"),
              ::testing::HasSubstr("m.txt:1:8: expected the skill level N, I or E, found \"X\""));
  EXPECT_THAT(parse("T_B001 N 13 2 2 2 2 2.5 3\n"),
              ::testing::HasSubstr("m.txt:1:21: expected grs_overall_performance as an integer"));
  EXPECT_THAT(parse("T_B001 N 13 2 2 2 2 2\n"),
              ::testing::HasSubstr("m.txt:1:22: expected 9 fields"));
  EXPECT_THAT(parse("T_B001 N 13 2 2 2 2 2 3\nT_B001 N 13 2 2 2 2 2 3\n"),
              ::testing::HasSubstr("m.txt:2:1: trial \"T_B001\" appears twice (first on line 1)"));
}

// --- JIGSAWS trees ----------------------------------------------------------

// The same demonstrations: ids, metadata, frames and label ids.
void ExpectSameDemonstrations(const Dataset& a, const Dataset& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id);
    EXPECT_EQ(a[i].metadata, b[i].metadata);
    EXPECT_EQ(a[i].primary_stream().frames(), b[i].primary_stream().frames());
    EXPECT_EQ(a[i].labels, b[i].labels);
  }
}

void ExpectFixtureDataset(const Dataset& d) {
  ASSERT_EQ(d.size(), 2u);  // B002 has no transcription.
  EXPECT_EQ(d.name(), "jigsaws-knot_tying");
  // Numeric order of the gestures in the fixture (G11, G2 / G1, G11), not lexical.
  EXPECT_EQ(d.vocabulary("gesture").names(), (std::vector<std::string>{"G1", "G2", "G11"}));
  const Demonstration& b = d[0];
  EXPECT_EQ(b.id, "Knot_Tying_B001");
  EXPECT_EQ(b.subject, "B");
  EXPECT_EQ(b.trial, 1);
  EXPECT_EQ(b.metadata.at("task"), "Knot_Tying");
  EXPECT_EQ(b.metadata.at("skill_level"), "N");
  EXPECT_EQ(b.metadata.at("grs"), "13");
  EXPECT_EQ(b.metadata.at("grs_quality_of_final_product"), "3");
  EXPECT_EQ(b.metadata.at("grs_respect_for_tissue"), "2");
  const TimeSeries& k = b.stream("kinematics");
  ASSERT_EQ(k.num_frames(), 8);
  EXPECT_EQ(k.rate_hz(), 30.0);
  // make_fixtures.py: value = trial index + frame / 100 + column / 10000.
  EXPECT_DOUBLE_EQ(k.frames()(7, 75), 1 + 0.07 + 0.0075);
  // "2 4 G11", "5 7 G2": 1-based inclusive -> frames 1..3 and 4..6; 0 and 7 unlabelled.
  const LabelTrack& g = *b.FindLabels("gesture");
  const std::vector<int32_t> expected = {kUnlabelled, 2, 2, 2, 1, 1, 1, kUnlabelled};
  EXPECT_EQ(g.labels(), expected);
  EXPECT_EQ(d[1].id, "Knot_Tying_C001");
  EXPECT_EQ(d[1].metadata.at("skill_level"), "I");
}

TEST(ImportersTest, ImportsTheSharedLayout) {
  std::vector<std::string> skipped;
  Dataset d = ImportJigsaws(kImport + "/jigsaws_a", {.task = "knot_tying", .skipped = &skipped});
  ExpectFixtureDataset(d);
  EXPECT_EQ(skipped, (std::vector<std::string>{"Knot_Tying_B002"}));
}

TEST(ImportersTest, BothLayoutsGiveTheSameDataset) {
  Dataset a = ImportJigsaws(kImport + "/jigsaws_a", {.task = "Knot_Tying"});
  Dataset b = ImportJigsaws(kImport + "/jigsaws_b", {.task = "KNOT_TYING"});
  ExpectFixtureDataset(b);
  ExpectSameDemonstrations(a, b);
  // The original release's task folder itself is also accepted.
  EXPECT_EQ(ImportJigsaws(kImport + "/jigsaws_b/Knot_Tying").size(), 2u);
}

TEST(ImportersTest, IncludesUnlabelledTrialsOnRequest) {
  Dataset d = ImportJigsaws(kImport + "/jigsaws_a", {.include_unlabelled = true});
  ASSERT_EQ(d.size(), 3u);
  const LabelTrack& g = *d[1].FindLabels("gesture");
  EXPECT_EQ(g.num_frames(), 5);
  for (int32_t id : g.labels()) EXPECT_EQ(id, kUnlabelled);
}

TEST(ImportersTest, ImportDoesNotDependOnThreads) {
  omp_set_num_threads(1);
  Dataset one = ImportJigsaws(kImport + "/jigsaws_b", {.include_unlabelled = true});
  omp_set_num_threads(3);
  Dataset three = ImportJigsaws(kImport + "/jigsaws_b", {.include_unlabelled = true});
  omp_set_num_threads(omp_get_num_procs());
  ASSERT_EQ(one.size(), three.size());
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].primary_stream().frames(), three[i].primary_stream().frames());
    EXPECT_EQ(one[i].labels, three[i].labels);
  }
}

TEST(ImportersTest, TreeErrorsNameTheFile) {
  TempDir tmp;
  const fs::path root = tmp.path() / "j";
  CopyTree(kImport + "/jigsaws_a", root);
  const std::string t = (root / "transcriptions/knot_tying/Knot_Tying_C001.txt").string();
  tmp.Write("j/transcriptions/knot_tying/Knot_Tying_C001.txt", "1 3 G1\n3 5 G11\n");
  // Two problems in one file stop there; the first is the overlap.
  EXPECT_THAT(
      InputErrorOf([&] { ImportJigsaws(root.string()); }),
      ::testing::HasSubstr(t + ":2:1: expected a start after the previous segment's end 3"));
  tmp.Write("j/transcriptions/knot_tying/Knot_Tying_C001.txt", "1 3 G1\n4 7 G11\n");
  EXPECT_THAT(InputErrorOf([&] { ImportJigsaws(root.string()); }),
              ::testing::HasSubstr(t + ":2:3: expected an end frame ≤ 6"));
  tmp.Write("j/transcriptions/knot_tying/Knot_Tying_C001.txt", "1 3 G1\n");
  // A transcription without kinematics is skipped and reported, as a
  // kinematics file without a transcription is (issue 15).
  tmp.Write("j/transcriptions/knot_tying/Knot_Tying_D001.txt", "1 3 G1\n");
  std::vector<std::string> skipped, without_kinematics;
  const Dataset partial = ImportJigsaws(
      root.string(), {.skipped = &skipped, .skipped_without_kinematics = &without_kinematics});
  EXPECT_EQ(partial.size(), 2u);
  EXPECT_EQ(skipped, (std::vector<std::string>{"Knot_Tying_B002"}));
  EXPECT_EQ(without_kinematics, (std::vector<std::string>{"Knot_Tying_D001"}));
  fs::remove(root / "transcriptions/knot_tying/Knot_Tying_D001.txt");
  // A stray file name.
  tmp.Write("j/kinematics/knot_tying/notes.csv", "x\n");
  EXPECT_THAT(InputErrorOf([&] { ImportJigsaws(root.string()); }),
              ::testing::HasSubstr("notes.csv: expected a kinematics file named "
                                   "Knot_Tying_<subject A-Z><trial NNN>.csv.gz"));
  fs::remove(root / "kinematics/knot_tying/notes.csv");
  // A trial missing from the meta file: an error unless require_meta is off.
  const std::string meta = (root / "meta/meta_file_Knot_Tying.txt").string();
  tmp.Write("j/meta/meta_file_Knot_Tying.txt", "Knot_Tying_B001\tN\t13\t2\t2\t2\t2\t2\t3\n");
  EXPECT_THAT(InputErrorOf([&] { ImportJigsaws(root.string()); }),
              ::testing::HasSubstr(meta + ": expected a line for trial Knot_Tying_C001, found "
                                          "none"));
  Dataset d = ImportJigsaws(root.string(), {.require_meta = false});
  EXPECT_EQ(d[0].metadata.at("grs"), "13");
  EXPECT_FALSE(d[1].metadata.contains("grs"));
  fs::remove(meta);
  EXPECT_THAT(InputErrorOf([&] { ImportJigsaws(root.string()); }),
              ::testing::HasSubstr(meta + ":"));
  EXPECT_EQ(ImportJigsaws(root.string(), {.require_meta = false}).size(), 2u);
  // Every bad trial is reported, in trial order.
  tmp.Write("j/kinematics/knot_tying/Knot_Tying_B001.csv", "a\n1\n");
  tmp.Write("j/kinematics/knot_tying/Knot_Tying_C001.csv", "b\n1\n");
  std::vector<Diagnostic> diagnostics;
  try {
    ImportJigsaws(root.string(), {.require_meta = false});
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& caught) {
    diagnostics = caught.diagnostics();
  }
  ASSERT_EQ(diagnostics.size(), 2u);
  EXPECT_THAT(diagnostics[0].where.file, ::testing::EndsWith("Knot_Tying_B001.csv"));
  EXPECT_THAT(diagnostics[1].where.file, ::testing::EndsWith("Knot_Tying_C001.csv"));
}

TEST(ImportersTest, AFolderInNeitherLayoutIsAnInputError) {
  TempDir tmp;
  EXPECT_THAT(InputErrorOf([&] { ImportJigsaws(tmp.path().string()); }),
              ::testing::HasSubstr("expected a JIGSAWS folder with kinematics/knot_tying/"));
}

// --- JIGSAWS, every task (--task all) ---------------------------------------

// The labels of one level as names ("" = unlabelled), to compare tracks of
// datasets whose vocabularies differ.
std::vector<std::string> LabelNames(const Dataset& d, size_t i, const std::string& level) {
  std::vector<std::string> out;
  const LabelVocabulary& vocabulary = d.vocabulary(level);
  for (int32_t id : d[i].FindLabels(level)->labels()) {
    out.push_back(id == kUnlabelled ? "" : vocabulary.names()[static_cast<size_t>(id)]);
  }
  return out;
}

std::vector<std::string> Ids(const Dataset& d) {
  std::vector<std::string> ids;
  for (const Demonstration& demo : d.demonstrations()) ids.push_back(demo.id);
  return ids;
}

// Checks that every frame of every trial of `d` is labelled with its task at
// level "task".
void ExpectTaskLevel(const Dataset& d) {
  for (size_t i = 0; i < d.size(); ++i) {
    const std::vector<std::string> names = LabelNames(d, i, kJigsawsTaskLevel);
    EXPECT_EQ(names.size(), static_cast<size_t>(d[i].primary_stream().num_frames()));
    for (const std::string& name : names) EXPECT_EQ(name, d[i].metadata.at("task")) << d[i].id;
  }
}

TEST(ImportersTest, FindsTheTasksPresentInEitherLayout) {
  const std::vector<std::string> three = {"Knot_Tying", "Needle_Passing", "Suturing"};
  EXPECT_EQ(JigsawsTasksPresent(kImport + "/jigsaws_all"), three);
  EXPECT_EQ(JigsawsTasksPresent(kImport + "/jigsaws_a"), (std::vector<std::string>{"Knot_Tying"}));
  EXPECT_EQ(JigsawsTasksPresent(kImport + "/jigsaws_b"), (std::vector<std::string>{"Knot_Tying"}));
  // The release's task folder itself, with or without a trailing '/'.
  EXPECT_EQ(JigsawsTasksPresent(kImport + "/jigsaws_b/Knot_Tying/"),
            (std::vector<std::string>{"Knot_Tying"}));
  TempDir tmp;
  EXPECT_TRUE(JigsawsTasksPresent(tmp.path().string()).empty());
  // A transcription folder alone makes its task present (and its import an error below).
  tmp.Write("transcriptions/suturing/Suturing_B001.txt", "1 2 G1\n");
  EXPECT_EQ(JigsawsTasksPresent(tmp.path().string()), (std::vector<std::string>{"Suturing"}));
}

TEST(ImportersTest, AllTasksGoIntoOneDatasetWithATaskLevel) {
  std::vector<std::string> skipped;
  Dataset d = ImportJigsaws(kImport + "/jigsaws_all", {.task = "all", .skipped = &skipped});
  EXPECT_EQ(d.name(), "jigsaws-all");
  // Tasks in the release's order, trials in theirs; Knot_Tying_B002 has no transcription.
  EXPECT_EQ(Ids(d),
            (std::vector<std::string>{"Knot_Tying_B001", "Knot_Tying_C001", "Needle_Passing_B001",
                                      "Needle_Passing_C001", "Needle_Passing_D001", "Suturing_B001",
                                      "Suturing_E001"}));
  EXPECT_EQ(skipped, (std::vector<std::string>{"Knot_Tying_B002"}));
  // Trial B001 of every task: distinct ids, one subject.
  EXPECT_EQ(d.subjects(), (std::vector<std::string>{"B", "C", "D", "E"}));
  EXPECT_EQ(d[2].subject, "B");
  EXPECT_EQ(d[2].trial, 1);
  // Two levels: one gesture vocabulary over the three tasks, by gesture number.
  ASSERT_EQ(d.vocabularies().size(), 2u);
  EXPECT_EQ(d.vocabulary("gesture").names(),
            (std::vector<std::string>{"G1", "G2", "G3", "G4", "G11"}));
  EXPECT_EQ(d.vocabulary(kJigsawsTaskLevel).names(),
            (std::vector<std::string>{"Knot_Tying", "Needle_Passing", "Suturing"}));
  ExpectTaskLevel(d);
  // G1 is one label id in every task: Knot_Tying_C001 "1 12 G1", Needle_Passing_B001
  // "1 9 G1", Suturing_B001 "1 8 G1".
  const int32_t g1 = *d.vocabulary("gesture").Find("G1");
  EXPECT_EQ(d[1].FindLabels("gesture")->labels()[0], g1);
  EXPECT_EQ(d[2].FindLabels("gesture")->labels()[0], g1);
  EXPECT_EQ(d[5].FindLabels("gesture")->labels()[0], g1);
  std::vector<std::string> suturing_b001(8, "G1");  // "1 8 G1", "9 26 G4".
  suturing_b001.resize(26, "G4");
  EXPECT_EQ(LabelNames(d, 5, "gesture"), suturing_b001);
  // Metadata as a one-task import writes it, from each task's own meta file.
  EXPECT_EQ(d[2].metadata.at("task"), "Needle_Passing");
  EXPECT_EQ(d[2].metadata.at("grs"), "10");
  EXPECT_EQ(d[6].metadata.at("task"), "Suturing");
  EXPECT_EQ(d[6].metadata.at("skill_level"), "E");
  // Any case of "all".
  EXPECT_EQ(ImportJigsaws(kImport + "/jigsaws_all", {.task = "ALL"}).size(), d.size());
}

TEST(ImportersTest, AllTasksMatchTheirOneTaskImports) {
  TempDir tmp;
  const fs::path root = tmp.path() / "j";
  CopyTree(kImport + "/jigsaws_all", root);
  for (bool third : {true, false}) {
    // Without the third task's folder: two tasks, the vocabularies without G4 and Suturing.
    if (!third) fs::remove_all(root / "Suturing");
    Dataset all = ImportJigsaws(root.string(), {.task = "all", .include_unlabelled = true});
    EXPECT_EQ(all.vocabulary(kJigsawsTaskLevel).size(), third ? 3 : 2);
    EXPECT_EQ(all.vocabulary("gesture").Find("G4").has_value(), third);
    ExpectTaskLevel(all);
    size_t next = 0;
    for (const std::string& task : JigsawsTasksPresent(root.string())) {
      Dataset one = ImportJigsaws(root.string(), {.task = task, .include_unlabelled = true});
      EXPECT_EQ(one.vocabularies().size(), 1u);
      for (size_t i = 0; i < one.size(); ++i, ++next) {
        ASSERT_LT(next, all.size());
        EXPECT_EQ(all[next].id, one[i].id);
        EXPECT_EQ(all[next].subject, one[i].subject);
        EXPECT_EQ(all[next].trial, one[i].trial);
        EXPECT_EQ(all[next].metadata, one[i].metadata);
        EXPECT_EQ(all[next].primary_stream().frames(), one[i].primary_stream().frames());
        EXPECT_EQ(LabelNames(all, next, "gesture"), LabelNames(one, i, "gesture"));
      }
    }
    EXPECT_EQ(next, all.size()) << "third task present: " << third;
  }
}

TEST(ImportersTest, AllTasksLoadBackAndDoNotDependOnThreads) {
  omp_set_num_threads(1);
  Dataset one = ImportJigsaws(kImport + "/jigsaws_all", {.task = "all"});
  omp_set_num_threads(3);
  Dataset three = ImportJigsaws(kImport + "/jigsaws_all", {.task = "all"});
  omp_set_num_threads(omp_get_num_procs());
  TempDir tmp;
  SaveDatasetFolder(three, tmp / "out");
  Dataset back = LoadDataset(tmp / "out");
  EXPECT_EQ(back.vocabularies(), one.vocabularies());
  ExpectSameDemonstrations(back, one);
  ExpectSameDemonstrations(three, one);
}

TEST(ImportersTest, AllTasksTakeTheOptionsOfOneTask) {
  TempDir tmp;
  const fs::path root = tmp.path() / "j";
  CopyTree(kImport + "/jigsaws_all", root);
  // A trial without a transcription in two tasks: skipped in both, or kept.
  fs::remove(root / "Suturing/transcriptions/Suturing_E001.txt");
  std::vector<std::string> skipped;
  EXPECT_EQ(ImportJigsaws(root.string(), {.task = "all", .skipped = &skipped}).size(), 6u);
  EXPECT_EQ(skipped, (std::vector<std::string>{"Knot_Tying_B002", "Suturing_E001"}));
  Dataset with = ImportJigsaws(root.string(), {.task = "all", .include_unlabelled = true});
  ASSERT_EQ(with.size(), 8u);
  EXPECT_EQ(LabelNames(with, 7, "gesture"), std::vector<std::string>(24, ""));
  EXPECT_EQ(LabelNames(with, 7, kJigsawsTaskLevel), std::vector<std::string>(24, "Suturing"));
  // A missing meta file: an error naming it, unless require_meta is off.
  const fs::path meta = root / "meta/meta_file_Needle_Passing.txt";
  fs::remove(meta);
  EXPECT_THAT(InputErrorOf([&] { ImportJigsaws(root.string(), {.task = "all"}); }),
              ::testing::HasSubstr(meta.string() + ":"));
  Dataset no_meta = ImportJigsaws(root.string(), {.task = "all", .require_meta = false});
  EXPECT_FALSE(no_meta[2].metadata.contains("grs"));
  EXPECT_EQ(no_meta[0].metadata.at("grs"), "13");
}

TEST(ImportersTest, AllTasksNameTheBrokenFileOfAnyTask) {
  TempDir tmp;
  const fs::path root = tmp.path() / "j";
  CopyTree(kImport + "/jigsaws_all", root);
  // A bad transcription in the third task, a bad kinematics row in the
  // second: both reported, in trial order, and nothing imported.
  const fs::path bad_t = root / "Suturing/transcriptions/Suturing_B001.txt";
  tmp.Write("j/Suturing/transcriptions/Suturing_B001.txt", "1 2 G1\n2 6 G4\n");
  const fs::path bad_k = root / "kinematics/needle_passing/Needle_Passing_C001.csv";
  fs::resize_file(bad_k, fs::file_size(bad_k) - 20);
  std::vector<Diagnostic> diagnostics;
  try {
    ImportJigsaws(root.string(), {.task = "all"});
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& caught) {
    diagnostics = caught.diagnostics();
  }
  ASSERT_EQ(diagnostics.size(), 2u);
  EXPECT_EQ(diagnostics[0].where.file, bad_k.string());
  EXPECT_EQ(diagnostics[1].where.file, bad_t.string());
  EXPECT_EQ(diagnostics[1].where.line, 2);
  // The one-task import of an intact task still works.
  EXPECT_EQ(ImportJigsaws(root.string(), {.task = "knot_tying"}).size(), 2u);
  // A task folder without its kinematics: an error naming the folder.
  CopyTree(kImport + "/jigsaws_all", tmp.path() / "k");
  fs::remove_all(tmp.path() / "k/Suturing/kinematics");
  EXPECT_THAT(InputErrorOf([&] { ImportJigsaws((tmp.path() / "k").string(), {.task = "all"}); }),
              ::testing::HasSubstr((tmp.path() / "k/Suturing").string() +
                                   ": expected the Suturing kinematics in kinematics/suturing/ "
                                   "(the shared copy) or Suturing/kinematics/AllGestures/"));
  fs::remove_all(tmp.path() / "k/kinematics/needle_passing");
  EXPECT_THAT(InputErrorOf([&] { ImportJigsaws((tmp.path() / "k").string(), {.task = "all"}); }),
              ::testing::HasSubstr((tmp.path() / "k/transcriptions/needle_passing").string() +
                                   ": expected the Needle_Passing kinematics"));
}

TEST(ImportersTest, AllTasksWithNoTaskPresentIsAnInputError) {
  TempDir tmp;
  const std::string message =
      InputErrorOf([&] { ImportJigsaws(tmp.path().string(), {.task = "all"}); });
  EXPECT_THAT(message, ::testing::HasSubstr(tmp.path().string() +
                                            ": expected at least one JIGSAWS task for --task all, "
                                            "found none (looked for kinematics/knot_tying/, "
                                            "Knot_Tying/kinematics/AllGestures/, "));
  EXPECT_THAT(message, ::testing::HasSubstr("Suturing/kinematics/AllGestures/"));
  // The release's task folder itself is the one task.
  Dataset d = ImportJigsaws(kImport + "/jigsaws_b/Knot_Tying", {.task = "all"});
  EXPECT_EQ(d.name(), "jigsaws-all");
  EXPECT_EQ(d.size(), 2u);
  ExpectTaskLevel(d);
  // An unknown task names "all" among the choices.
  EXPECT_THAT(testing::InvalidArgumentMessage(
                  [] { ImportJigsaws(kImport + "/jigsaws_all", {.task = "every"}); }),
              ::testing::HasSubstr("expected knot_tying, needle_passing or suturing (or all"));
}

// --- Properties: random files read back exactly -----------------------------

TEST(ImportersTest, RandomTranscriptionsCoverExactlyTheirFrames) {
  uint64_t state = 11;
  for (int round = 0; round < 50; ++round) {
    const int64_t frames = 1 + static_cast<int64_t>(SplitMix64(state) % 40);
    // Brute force: a random labelling with gaps, its runs written as 1-based
    // inclusive segments, must come back frame by frame.
    std::vector<int32_t> truth(static_cast<size_t>(frames));
    for (auto& g : truth) g = static_cast<int32_t>(SplitMix64(state) % 4);  // 0 = gap
    std::string text;
    for (int64_t t = 0; t < frames;) {
      int64_t e = t;
      while (e + 1 < frames && truth[static_cast<size_t>(e + 1)] == truth[static_cast<size_t>(t)])
        ++e;
      if (truth[static_cast<size_t>(t)] != 0)
        text += fmt::format("{} {} G{}\n", t + 1, e + 1, truth[static_cast<size_t>(t)]);
      t = e + 1;
    }
    std::vector<int32_t> back(static_cast<size_t>(frames), 0);
    for (const JigsawsSegment& s : ParseJigsawsTranscription(text, "r.txt", frames)) {
      for (int64_t f = s.first; f <= s.last; ++f) back[static_cast<size_t>(f - 1)] = s.gesture;
    }
    EXPECT_EQ(back, truth) << text;
  }
}

// --- The real files (skipped where ../shared/data is absent) ----------------

TEST(ImportersTest, RealJigsawsCountsMatchSourceMd) {
  const std::string root = kShared + "/jigsaws";
  if (!fs::exists(root + "/kinematics/knot_tying")) GTEST_SKIP() << root << " is absent";
  // SOURCE.md "Counts": Knot_Tying 36 labelled trials, 62,084 frames (no labels for B005, H001,
  // I004); Needle_Passing 28 trials, 90,848 frames. The frame counts are the
  // kinematics frames of the trials with labels (all frames, labelled or not).
  struct Expected {
    const char* task;
    size_t trials;
    int64_t frames;
  };
  for (const Expected& e :
       {Expected{"knot_tying", 36, 62084}, Expected{"needle_passing", 28, 90848}}) {
    std::vector<std::string> skipped;
    Dataset d = ImportJigsaws(root, {.task = e.task, .skipped = &skipped});
    EXPECT_EQ(d.size(), e.trials) << e.task;
    DatasetSummary s = Summarize(d);
    EXPECT_EQ(s.frames, e.frames) << e.task;
    if (std::string(e.task) == "knot_tying") {
      EXPECT_EQ(skipped, (std::vector<std::string>{"Knot_Tying_B005", "Knot_Tying_H001",
                                                   "Knot_Tying_I004"}));
      EXPECT_EQ(d.vocabulary("gesture").names(),
                (std::vector<std::string>{"G1", "G11", "G12", "G13", "G14", "G15"}));
      EXPECT_EQ(d.subjects().size(), 8u);
    } else {
      EXPECT_EQ(skipped.size(), 12u);
      EXPECT_FALSE(d.vocabulary("gesture").Find("G7").has_value());
    }
  }
}

TEST(ImportersTest, RealJigsawsAllTasksCountsMatchSourceMd) {
  const std::string root = kShared + "/jigsaws";
  if (!fs::exists(root + "/kinematics/knot_tying")) GTEST_SKIP() << root << " is absent";
  // SOURCE.md: Knot_Tying 36 trials (62,084 frames) + Needle_Passing 28 (90,848).
  // Suturing is counted too where a copy adds it (its count is not in SOURCE.md).
  const std::vector<std::string> tasks = JigsawsTasksPresent(root);
  ASSERT_GE(tasks.size(), 2u);
  EXPECT_EQ(tasks[0], "Knot_Tying");
  EXPECT_EQ(tasks[1], "Needle_Passing");
  std::vector<std::string> skipped;
  Dataset d = ImportJigsaws(root, {.task = "all", .skipped = &skipped});
  EXPECT_EQ(d.name(), "jigsaws-all");
  EXPECT_EQ(d.vocabulary(kJigsawsTaskLevel).names(), tasks);
  EXPECT_EQ(d.Filter({.metadata = {{"task", "Knot_Tying"}}}).size(), 36u);
  EXPECT_EQ(d.Filter({.metadata = {{"task", "Needle_Passing"}}}).size(), 28u);
  DatasetSummary s = Summarize(d);
  const LevelSummary& task_level = s.levels[1];
  ASSERT_EQ(task_level.level, kJigsawsTaskLevel);
  EXPECT_EQ(task_level.unlabelled_frames, 0);
  EXPECT_EQ(task_level.labels[0].frames, 62084);
  EXPECT_EQ(task_level.labels[1].frames, 90848);
  if (tasks.size() == 2) {
    EXPECT_EQ(d.size(), 64u);
    EXPECT_EQ(s.frames, 62084 + 90848);
    EXPECT_EQ(skipped.size(), 15u);
    // Knot_Tying's G1, G11-G15 and Needle_Passing's G1-G11 without G7: one vocabulary.
    EXPECT_EQ(d.vocabulary("gesture").names(),
              (std::vector<std::string>{"G1", "G2", "G3", "G4", "G5", "G6", "G8", "G9", "G10",
                                        "G11", "G12", "G13", "G14", "G15"}));
  }
  EXPECT_EQ(d.subjects().size(), 8u);
}

}  // namespace
}  // namespace apprentice::io
