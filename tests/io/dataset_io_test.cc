// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/dataset_io.h"

#include <omp.h>

#include "apprentice/io/csv.h"
#include "apprentice/io/file.h"
#include "apprentice/io/importers.h"
#include "test_paths.h"
#include "test_util.h"

namespace apprentice::io {
namespace {

using ::testing::HasSubstr;

const std::string kExample = apprentice::testing::SourceDir() + "/examples/workbench";

TEST(DatasetIoTest, LoadsTheShippedExample) {
  Dataset d = LoadDataset(kExample);
  ASSERT_EQ(d.size(), 6u);
  EXPECT_EQ(d.name(), "workbench");
  EXPECT_EQ(d.subjects(), (std::vector<std::string>{"s1", "s2", "s3"}));
  const Demonstration& s1 = d[*d.Find("s1_1")];
  EXPECT_EQ(s1.subject, "s1");
  EXPECT_EQ(s1.trial, 1);
  EXPECT_EQ(s1.primary_stream().num_channels(), 17);
  EXPECT_EQ(d.vocabulary("operation").names(),
            (std::vector<std::string>{"grasp", "place", "pour"}));
  // s1_1.labels.csv: grasp [0, 1.8943) s at 30 Hz covers frames 0..56 (56/30 = 1.8667 < 1.8943 <=
  // 57/30).
  const LabelTrack& ops = *s1.FindLabels("operation");
  EXPECT_EQ(ops[56], d.vocabulary("operation").Id("grasp"));
  EXPECT_EQ(ops[57], d.vocabulary("operation").Id("pour"));
  DatasetSummary s = Summarize(d);
  EXPECT_EQ(s.frames, 1204);
  EXPECT_EQ(s.levels.front().unlabelled_frames, 0);
}

TEST(DatasetIoTest, LoadingDoesNotDependOnThreads) {
  omp_set_num_threads(1);
  Dataset one = LoadDataset(kExample);
  omp_set_num_threads(2);
  Dataset two = LoadDataset(kExample);
  EXPECT_EQ(DumpJson(DatasetSummaryToJson(Summarize(one))),
            DumpJson(DatasetSummaryToJson(Summarize(two))));
  for (size_t i = 0; i < one.size(); ++i)
    EXPECT_EQ(one[i].primary_stream().frames(), two[i].primary_stream().frames());
}

TEST(DatasetIoTest, IndexRoundTripsThroughJson) {
  DatasetIndex index = ReadDatasetIndex(kExample);
  std::string text = DumpJson(DatasetIndexToJson(index));
  EXPECT_EQ(text,
            ReadInputFile(kExample + "/dataset.json"));  // The shipped file is our own output.
  DatasetIndex again = ParseDatasetIndex(text, "x.json");
  EXPECT_EQ(DumpJson(DatasetIndexToJson(again)), text);
}

TEST(DatasetIoTest, SaveAndLoadRoundTrip) {
  testing::TempDir dir;
  Dataset d = LoadDataset(kExample);
  SaveDataset(d, dir / "copy");
  Dataset back = LoadDataset(dir / "copy");
  ASSERT_EQ(back.size(), d.size());
  for (size_t i = 0; i < d.size(); ++i) {
    EXPECT_EQ(back[i].id, d[i].id);
    EXPECT_EQ(back[i].subject, d[i].subject);
    EXPECT_EQ(back[i].trial, d[i].trial);
    EXPECT_EQ(back[i].primary_stream().frames(), d[i].primary_stream().frames());
    EXPECT_EQ(back[i].primary_stream().timestamps(), d[i].primary_stream().timestamps());
    EXPECT_EQ(back[i].labels, d[i].labels);
  }
}

TEST(DatasetIoTest, InitBuildsIndexWithPatternAndRate) {
  testing::TempDir dir;
  dir.Write("bottle/alice-3.csv", "a,b\n1,2\n3,4\n5,6\n");
  dir.Write("bottle/alice-3.labels.csv", "start,end,label\n0,2,pour\n2,3,grasp\n");
  dir.Write("hammer/bob-10.csv", "a,b\n1,2\n");
  DatasetIndex index =
      InitDataset(dir.path().string(), {.pattern = "{object}/{subject}-{trial}.csv",
                                        .rate_hz = 10.0,
                                        .level = "operation",
                                        .label_units = LabelUnits::kFrames});
  ASSERT_EQ(index.demonstrations.size(), 2u);
  const auto& a = index.demonstrations[0];
  EXPECT_EQ(a.id, "bottle/alice-3");
  EXPECT_EQ(a.subject, "alice");
  EXPECT_EQ(a.trial, 3);
  EXPECT_EQ(a.metadata.at("object"), "bottle");
  EXPECT_EQ(a.labels.at("operation").file, "bottle/alice-3.labels.csv");
  EXPECT_EQ(index.demonstrations[1].trial, 10);
  EXPECT_EQ(index.levels.at("operation").names(),
            (std::vector<std::string>{"grasp", "pour"}));  // Sorted.
  EXPECT_EQ(index.streams[0].rate_hz, 10.0);
  WriteDatasetIndex(dir.path().string(), index);
  Dataset d = LoadDataset(dir.path().string());
  EXPECT_EQ(d[0].FindLabels("operation")->labels(), (std::vector<int32_t>{1, 1, 0}));
}

// dataset init --time-column (issue 21): recorded in the index as the stream's
// "time_column", so that every later load reads the files the same way.
TEST(DatasetIoTest, InitAndLoadWithANamedTimeColumn) {
  testing::TempDir dir;
  dir.Write("a.csv", "x,stamp,y\n1,0.5,2\n3,0.75,4\n");
  dir.Write("b.csv", "stamp,x,y\n0,5,6\n");
  DatasetIndex index = InitDataset(dir.path().string(), {.time_column = "stamp"});
  EXPECT_EQ(index.time_columns.at("signal"), "stamp");
  ASSERT_EQ(index.streams[0].channels.size(), 2u);
  const Json json = DatasetIndexToJson(index);
  EXPECT_EQ(json["streams"][0]["time_column"], "stamp");
  EXPECT_EQ(ParseDatasetIndex(json.dump(), "d.json").time_columns, index.time_columns);
  WriteDatasetIndex(dir.path().string(), index);
  const Dataset d = LoadDataset(dir.path().string());
  EXPECT_EQ(d[0].primary_stream().timestamps(), (std::vector<double>{0.5, 0.75}));
  EXPECT_EQ(d[0].primary_stream().frames()(1, 1), 4.0);

  // A file without the column, at init and at load: the file and the column named.
  dir.Write("c.csv", "x,y\n1,2\n");
  const std::string init_error = apprentice::testing::MessageOf<InputError>(
      [&] { InitDataset(dir.path().string(), {.time_column = "stamp"}); });
  EXPECT_THAT(init_error, HasSubstr("c.csv:1:1: expected a time column named \"stamp\""));
  dir.Write("a.csv", "x,y\n1,2\n");
  const std::string load_error =
      apprentice::testing::MessageOf<InputError>([&] { LoadDataset(dir.path().string()); });
  EXPECT_THAT(load_error, HasSubstr("a.csv:1:1: expected a time column named \"stamp\""));
  EXPECT_THAT(apprentice::testing::InvalidArgumentMessage(
                  [&] { InitDataset(dir.path().string(), {.time_column = ""}); }),
              HasSubstr("--time-column: expected a column name"));

  // The time column cannot also be a channel.
  Json bad = json;
  bad["streams"][0]["time_column"] = "x";
  EXPECT_THAT(
      apprentice::testing::MessageOf<InputError>([&] { ParseDatasetIndex(bad.dump(), "d.json"); }),
      HasSubstr("d.json:/streams/0/time_column: time column \"x\" is also a channel"));
}

class RecordingReporter : public Reporter {
 public:
  void Log(LogLevel, std::string_view) override {}
  void Progress(std::string_view task, int64_t done, int64_t total) override {
    last = std::string(task) + " " + std::to_string(done) + "/" + std::to_string(total);
  }
  std::string last;
};

TEST(DatasetIoTest, InitAndLoadReportProgressToTheEnd) {
  RecordingReporter r;
  InitDataset(kExample, {.pattern = "{subject}_{trial}.csv", .reporter = &r});
  EXPECT_EQ(r.last, "validating 6/6");
  LoadDataset(kExample, {.reporter = &r});
  EXPECT_EQ(r.last, "loading 6/6");
}

TEST(DatasetIoTest, SaveKeepsTheStartTimeOfARateSeries) {
  testing::TempDir dir;
  Demonstration demo;
  demo.id = "d";
  demo.streams.emplace_back(
      "s", TimeSeries::WithRate(FrameMatrix::Constant(4, 1, 1.0), {{"a", ""}}, 2.0, 3.0));
  Dataset d("x", {StreamDefinition{"s", {{"a", ""}}, std::nullopt}}, {}, {demo});
  SaveDataset(d, dir / "out");
  Dataset back = LoadDataset(dir / "out");
  EXPECT_EQ(back[0].primary_stream().timestamps(), (std::vector<double>{3.0, 3.5, 4.0, 4.5}));
}

TEST(DatasetIoTest, InitWithOnlyEmptyLabelFilesStillDeclaresTheLevel) {
  testing::TempDir dir;
  dir.Write("a.csv", "time,x\n0,1\n");
  dir.Write("a.labels.csv", "start,end,label\n");
  DatasetIndex index = InitDataset(dir.path().string());
  ASSERT_EQ(index.levels.count("label"), 1u);
  EXPECT_EQ(index.levels.at("label").size(), 0);
  WriteDatasetIndex(dir.path().string(), index);
  Dataset d = LoadDataset(dir.path().string());  // What init writes, check reads.
  EXPECT_EQ(d[0].FindLabels("label")->labels(), (std::vector<int32_t>{kUnlabelled}));
}

TEST(DatasetIoTest, InitNamesEveryBadFileAndWritesNothing) {
  testing::TempDir dir;
  dir.Write("a.csv", "time,x\n0,1\n");
  dir.Write("b.csv", "time,x\n0,1\n0,2\n");
  dir.Write("c.csv", "time,y\n0,1\n");
  dir.Write("d.csv", "time,x\n0,1\n");
  dir.Write("d.labels.csv", "start,end,label\n0,5,grasp\n");
  try {
    InitDataset(dir.path().string());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    ASSERT_EQ(e.diagnostics().size(), 3u);
    EXPECT_EQ(e.diagnostics()[0].where.file, dir / "b.csv");
    EXPECT_EQ(e.diagnostics()[0].where.line, 3);
    EXPECT_THAT(e.diagnostics()[1].message,
                ::testing::HasSubstr("expected the channels x (as in a.csv), found y"));
    EXPECT_THAT(e.diagnostics()[2].message, ::testing::HasSubstr("beyond the stream's end"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "dataset.json"));
  APPRENTICE_EXPECT_THROW_WITH(InitDataset(dir / "none"), InputError, "found no such folder");
  APPRENTICE_EXPECT_THROW_WITH(InitDataset(dir.path().string(), {.pattern = "{subject"}),
                               InvalidArgument, "unclosed '{'");
}

// Issue 15: finite times whose span overflows gave "inf s" with exit 0 from
// `dataset check` and exit 2 with --json; they are bad input where read.
TEST(DatasetIoTest, ATimeSpanThatOverflowsIsBadInput) {
  testing::TempDir dir;
  dir.Write("a.csv", "time,x\n0,1\n1,2\n2,3\n");
  WriteDatasetIndex(dir.path().string(), InitDataset(dir.path().string()));
  dir.Write("a.csv", "time,x\n-1e308,1\n0,2\n1e308,3\n");
  const std::string expected =
      dir / "a.csv" +
      ":4:1: column \"time\": expected times spanning a finite number of seconds, found 1e+308 "
      "after a first time of -1e+308";
  EXPECT_THAT(testing::MessageOf<InputError>([&] { LoadDataset(dir.path().string()); }),
              ::testing::HasSubstr(expected));
  EXPECT_THAT(testing::MessageOf<InputError>([&] { InitDataset(dir.path().string()); }),
              ::testing::HasSubstr(expected));
}

TEST(DatasetIoTest, IndexValidation) {
  auto error_of = [](const std::string& text) {
    try {
      ParseDatasetIndex(text, "dataset.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string head =
      R"({"format": "apprentice-dataset", "version": 1, "streams": [{"name": "g", "channels": ["a"]}], )";
  EXPECT_EQ(error_of(head + R"("demonstrations": [{"id": "x", "streams": {}}]})"),
            "dataset.json:/demonstrations/0/streams: missing stream \"g\", expected a file for "
            "every defined stream");
  EXPECT_EQ(
      error_of(
          head +
          R"("demonstrations": [{"id": "x", "streams": {"g": "x.csv"}, "labels": {"op": "l.csv"}}]})"),
      "dataset.json:/demonstrations/0/labels/op: label level \"op\" has no vocabulary in "
      "\"levels\", expected a declared level");
  EXPECT_EQ(
      error_of(head +
               R"("demonstrations": [{"id": "x", "streams": {"g": "x.csv"}, "trial": 1.5}]})"),
      "dataset.json:/demonstrations/0/trial: expected an integer, found the number 1.5");
  EXPECT_EQ(error_of(head + R"("demonstrations": [], "extra": 1})"),
            "dataset.json:/extra: unknown member \"extra\", expected one of \"format\", "
            "\"version\", \"name\", \"streams\", \"levels\", \"demonstrations\"");
  EXPECT_EQ(
      error_of(
          R"({"format": "apprentice-dataset", "version": 1, "streams": [{"name": "g", "channels": ["time"]}], "demonstrations": []})"),
      "dataset.json:/streams/0/channels/0: channel name \"time\" is reserved for the time column, "
      "expected another name");
  EXPECT_EQ(
      error_of(
          R"({"format": "apprentice-dataset", "version": 1, "streams": [], "demonstrations": []})"),
      "dataset.json:/streams: expected at least one stream definition, found an empty array");
}

// --- Writing ----------------------------------------------------------------

TEST(DatasetIoTest, SavedFoldersLoadBackAndAreNotOverwritten) {
  testing::TempDir tmp;
  Dataset d = ImportJigsaws(apprentice::testing::TestDataDir() + "/import/jigsaws_a",
                            {.include_unlabelled = true});
  const std::string out = tmp / "out";
  SaveDatasetFolder(d, out);
  EXPECT_FALSE(std::filesystem::exists(out + ".partial"));
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(out) / ".apprentice-partial"));
  Dataset back = LoadDataset(out);
  ASSERT_EQ(back.size(), d.size());
  for (size_t i = 0; i < d.size(); ++i) {
    EXPECT_EQ(back[i].id, d[i].id);
    EXPECT_EQ(back[i].subject, d[i].subject);
    EXPECT_EQ(back[i].trial, d[i].trial);
    EXPECT_EQ(back[i].metadata, d[i].metadata);
    EXPECT_EQ(back[i].primary_stream().frames(), d[i].primary_stream().frames());
    EXPECT_EQ(back[i].labels, d[i].labels);
  }
  EXPECT_EQ(back.vocabulary("gesture"), d.vocabulary("gesture"));
  EXPECT_EQ(back.streams(), d.streams());
  // A non-empty folder is refused unless overwriting is asked for.
  Dataset libras =
      ImportLibras(apprentice::testing::TestDataDir() + "/import/libras/movement_libras_tiny.data");
  EXPECT_THAT(testing::InvalidArgumentMessage([&] { SaveDatasetFolder(libras, out); }),
              ::testing::HasSubstr("exists and is not an empty folder"));
  SaveDatasetFolder(libras, out, {.overwrite = true});
  EXPECT_EQ(LoadDataset(out).name(), "libras");
  EXPECT_FALSE(std::filesystem::exists(out + ".replaced"));
  // A foreign DIR.partial is not removed; a leftover of an interrupted run is.
  std::filesystem::create_directories(tmp / "new.partial");
  EXPECT_THAT(testing::InvalidArgumentMessage([&] { SaveDatasetFolder(libras, tmp / "new"); }),
              ::testing::HasSubstr("is not the leftover of an interrupted import"));
  tmp.Write("new.partial/.apprentice-partial", "");
  SaveDatasetFolder(libras, tmp / "new");
  EXPECT_EQ(LoadDataset(tmp / "new").size(), 3u);
  // An empty existing folder is fine.
  std::filesystem::create_directories(tmp / "empty");
  SaveDatasetFolder(libras, tmp / "empty");
  EXPECT_EQ(LoadDataset(tmp / "empty").size(), 3u);
}

}  // namespace
}  // namespace apprentice::io
