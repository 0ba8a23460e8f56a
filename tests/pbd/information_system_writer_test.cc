// SPDX-License-Identifier: Apache-2.0
// Tests of pbd/information_system_writer.cc: round trips with the reader,
// determinism, the folder transaction, and checks before any write.
#include "apprentice/pbd/information_system.h"

#include "information_system_fixtures.h"

namespace apprentice::pbd {
namespace {

using namespace fixtures;

TEST(InformationSystem, WriterAndOpenRoundTrip) {
  TempDir tmp;
  const std::string root = tmp / "is";
  BuildTree(root);
  EXPECT_FALSE(fs::exists(root + ".partial"));
  EXPECT_FALSE(fs::exists(root + "/.apprentice-partial"));

  const InformationSystem sys = OpenInformationSystem(root);
  EXPECT_EQ(sys.root, root);
  ASSERT_EQ(sys.generator.has_value(), true);
  EXPECT_EQ(sys.generator->dump(), "{\"seed\":7}");
  EXPECT_EQ(io::DumpJson(ToJson(sys.workbench)), io::DumpJson(ToJson(Tiny().workbench)));
  EXPECT_EQ(io::DumpJson(primitives::ConfigToJson(sys.config)),
            io::DumpJson(primitives::ConfigToJson({})));
  ASSERT_EQ(sys.objects.size(), 1u);
  const ObjectEntry& bottle = sys.object("bottle");
  EXPECT_EQ(io::DumpJson(ToJson(bottle.spec)), io::DumpJson(ToJson(Tiny().objects[0])));
  EXPECT_EQ(bottle.folder, root + "/bottle");
  EXPECT_EQ(bottle.configuration_folder, root + "/bottle/configuration");
  ASSERT_EQ(bottle.operations.size(), 2u);
  const OperationEntry& g = bottle.operation("G");
  EXPECT_EQ(g.models_folder, root + "/bottle/G/models");
  EXPECT_TRUE(fs::is_directory(g.models_folder));
  // Sorted by folder name: s1-000 before s2-001 although written after it.
  ASSERT_EQ(g.demonstrations.size(), 2u);
  EXPECT_EQ(g.demonstrations[0].id, "bottle-G-s1-000");
  EXPECT_EQ(g.demonstrations[0].subject, "s1");
  EXPECT_EQ(g.demonstrations[0].folder, root + "/bottle/G/demonstrations/bottle-G-s1-000");
  EXPECT_EQ(g.demonstrations[1].subject, "s2");
  EXPECT_EQ(bottle.operation("P").demonstrations.size(), 1u);
  ASSERT_EQ(bottle.processes.size(), 1u);
  const ProcessEntry& p = bottle.processes[0];
  EXPECT_EQ(p.folder_name, "G@L1-P@L2~s1-000");
  EXPECT_EQ(p.name, "G-P");
  EXPECT_EQ(p.steps, ProcessSteps());
  EXPECT_EQ(p.process, 0);
  EXPECT_EQ(p.recording.id, "bottle-proc-s1-000");
  EXPECT_EQ(p.recording.subject, "s1");
  EXPECT_EQ(sys.catalogue().objects.size(), 1u);
  EXPECT_THROW((void)sys.object("hammer"), InvalidArgument);

  ExpectSameRecording(sys.ReadRecording(p.recording, RecordingVariables()),
                      Expected(Synthetic("bottle-proc-s1-000", "s1", 0.9)));
  ExpectSameRecording(sys.ReadRecording(g.demonstrations[1], RecordingVariables()),
                      Expected(Synthetic("bottle-G-s2-001", "s2")));
  EXPECT_EQ(ReadTruthFile(p.recording.folder + "/truth.json"), ProcessTruth());
  // An operation demonstration without a given truth: the whole recording
  // (0 s to the glove's end_time 3 s = 2.98 + 0.02).
  EXPECT_EQ(ReadTruthFile(g.demonstrations[1].folder + "/truth.json"),
            (std::vector<TruthSegment>{{"G", "", 0.0, 2.98 + 2.98 / 149}}));
  // calibration.json of section 3.3.
  EXPECT_EQ(ReadText(root + "/bottle/P/calibration.json"),
            "{\n  \"format\": \"apprentice-pbd-calibration\",\n  \"version\": 1,\n  \"operation\": "
            "\"P\",\n  \"calibration\": [\n    0.0,\n    0.0,\n    -0.4\n  ],\n  "
            "\"object_length_m\": 0.25\n}\n");
}

TEST(InformationSystem, DatasetIndexIsLoadable) {
  TempDir tmp;
  const std::string root = tmp / "is";
  BuildTree(root);
  const Dataset d = io::LoadDataset(root);
  ASSERT_EQ(d.size(), 4u);
  EXPECT_EQ(d.name(), "is");
  ASSERT_EQ(d.streams().size(), 2u);
  EXPECT_EQ(d.streams()[0].name, "glove");
  EXPECT_EQ(d.streams()[1].channels[2].unit, "m");
  EXPECT_EQ(d.vocabulary("operation").names(), (std::vector<std::string>{"G", "P"}));

  const Demonstration& g = d[*d.Find("bottle-G-s2-001")];
  EXPECT_EQ(g.subject, "s2");
  EXPECT_EQ(g.trial, 3);
  EXPECT_EQ(*g.FindMetadata("object"), "bottle");
  EXPECT_EQ(*g.FindMetadata("operation"), "G");
  EXPECT_EQ(*g.FindMetadata("note"), "synthetic");
  EXPECT_EQ(g.stream("glove").frames(), Synthetic("x", "").stream("glove").frames());
  // Default truth: every frame is G.
  EXPECT_EQ(g.FindLabels("operation")->labels(), std::vector<int32_t>(150, 0));

  // Given truth [0.2, 2.5): frames 10 ... 124 at 50 Hz.
  const Demonstration& g0 = d[*d.Find("bottle-G-s1-000")];
  const auto& labels0 = g0.FindLabels("operation")->labels();
  EXPECT_EQ(std::count(labels0.begin(), labels0.end(), 0), 115);
  EXPECT_EQ(labels0[9], kUnlabelled);
  EXPECT_EQ(labels0[10], 0);
  EXPECT_EQ(labels0[124], 0);
  EXPECT_EQ(labels0[125], kUnlabelled);

  // The process: G on [0, 1.3) = frames 0 ... 64, P on [1.3, 3) = 65 ... 149.
  const Demonstration& proc = d[*d.Find("bottle-proc-s1-000")];
  EXPECT_EQ(*proc.FindMetadata("process"), "G-P");
  EXPECT_EQ(*proc.FindMetadata("locations"), "L1-L2");
  EXPECT_EQ(proc.FindMetadata("operation"), nullptr);
  const auto& labels = proc.FindLabels("operation")->labels();
  EXPECT_EQ(labels[64], 0);
  EXPECT_EQ(labels[65], 1);
  EXPECT_EQ(std::count(labels.begin(), labels.end(), 1), 85);
}

TEST(InformationSystem, BatchAddEqualsOneByOneAndRepeatsExactly) {
  // The batch form extracts in parallel; the bytes must equal those of
  // sequential single adds, and two runs must agree.
  TempDir tmp;
  std::vector<Demonstration> demos;
  for (int i = 0; i < 6; ++i) {
    demos.push_back(Synthetic(fmt::format("bottle-G-s1-{:03}", i), "s1", 0.1 * i));
  }
  auto write = [&](const std::string& root, bool batch) {
    auto w = InformationSystemWriter::Create(root, Tiny(), {});
    if (batch) {
      std::vector<WriterRecording> items;
      for (const auto& d : demos) items.push_back({.raw = &d, .operation = "G"});
      w.Add("bottle", items);
    } else {
      for (const auto& d : demos) w.AddOperationDemonstration("bottle", "G", d);
    }
    EXPECT_EQ(w.size(), 6);
    w.Commit();
  };
  write(tmp / "a", true);
  write(tmp / "b", false);
  write(tmp / "c", true);
  // dataset.json names the tree ("a", "b", "c"); everything else is equal.
  auto contents = [&](const std::string& name) {
    auto c = TreeContents(tmp / name);
    c.erase("dataset.json");
    return c;
  };
  const auto a = contents("a");
  // 17 files per recording (2 raw streams, 11 primitive files, hand.csv,
  // recording.json, truth.json, operation.labels.csv) and 6 others
  // (information-system.json, workbench.json, primitives.json, object.json,
  // two calibration.json).
  EXPECT_EQ(a.size(), 6 * 17u + 6u);
  EXPECT_EQ(a, contents("b"));
  EXPECT_EQ(a, contents("c"));
}

TEST(InformationSystem, NothingVisibleUnderRootBeforeCommit) {
  TempDir tmp;
  const std::string root = tmp / "is";
  {
    auto w = InformationSystemWriter::Create(root, Tiny(), {});
    const Demonstration d = Synthetic("bottle-G-s1-000", "s1");
    w.AddOperationDemonstration("bottle", "G", d);
    EXPECT_FALSE(fs::exists(root));
    EXPECT_TRUE(fs::exists(root + ".partial/bottle/G/demonstrations/bottle-G-s1-000/hand.csv"));
    EXPECT_TRUE(fs::exists(root + ".partial/.apprentice-partial"));
  }  // destroyed without Commit
  EXPECT_FALSE(fs::exists(root + ".partial"));
  EXPECT_FALSE(fs::exists(root));
}

TEST(InformationSystem, CommitRefusesAnExistingRoot) {
  TempDir tmp;
  const std::string root = tmp / "is";
  tmp.Write("is/keep.txt", "mine");
  EXPECT_EQ(
      InvalidArgumentMessage([&] { (void)InformationSystemWriter::Create(root, Tiny(), {}); }),
      root + ": exists and is not an empty folder, expected a new or empty folder");
  EXPECT_FALSE(fs::exists(root + ".partial"));

  // ROOT appearing between Create and Commit.
  const std::string other = tmp / "late";
  auto w = InformationSystemWriter::Create(other, Tiny(), {});
  tmp.Write("late/keep.txt", "mine");
  APPRENTICE_EXPECT_THROW_WITH(w.Commit(), IoError, "appeared while");
  EXPECT_EQ(ReadText(tmp / "late/keep.txt"), "mine");

  // An empty ROOT folder is replaced; a trailing slash is the same folder.
  fs::create_directories(tmp / "empty");
  auto empty_root = InformationSystemWriter::Create(tmp / "empty/", Tiny(), {});
  empty_root.Commit();
  EXPECT_TRUE(fs::exists(tmp / "empty/information-system.json"));
  EXPECT_FALSE(fs::exists(tmp / "empty/dataset.json"));  // no recording, no index
  EXPECT_NO_THROW((void)OpenInformationSystem(tmp / "empty"));
}

TEST(InformationSystem, LeftoverPartialFolders) {
  TempDir tmp;
  // A leftover of an interrupted writer (it has the marker) is replaced.
  tmp.Write("a.partial/.apprentice-partial", "");
  tmp.Write("a.partial/junk", "x");
  InformationSystemWriter::Create(tmp / "a", Tiny(), {}).Commit();
  EXPECT_FALSE(fs::exists(tmp / "a/junk"));
  // Anything else is not touched.
  tmp.Write("b.partial/mine", "x");
  EXPECT_EQ(
      InvalidArgumentMessage([&] { (void)InformationSystemWriter::Create(tmp / "b", Tiny(), {}); }),
      tmp / "b.partial" +
          ": exists and is not the leftover of an interrupted writer (it has no "
          ".apprentice-partial file), expected no such path; move it away");
  EXPECT_TRUE(fs::exists(tmp / "b.partial/mine"));
}

TEST(InformationSystem, AddChecksEverythingFirst) {
  TempDir tmp;
  auto w = InformationSystemWriter::Create(tmp / "is", Tiny(), {});
  const Demonstration d = Synthetic("bottle-G-s1-000", "s1");
  const Demonstration second = Synthetic("bottle-G-s1-001", "s1");
  w.AddOperationDemonstration("bottle", "G", d);
  EXPECT_EQ(InvalidArgumentMessage([&] { w.AddOperationDemonstration("bottle", "G", d); }),
            "demonstration id \"bottle-G-s1-000\" is already in the information system, expected "
            "unique ids");
  EXPECT_EQ(InvalidArgumentMessage([&] { w.AddOperationDemonstration("bottle", "X", second); }),
            "object \"bottle\" has no operation \"X\", expected one of \"G\", \"P\"");
  EXPECT_EQ(InvalidArgumentMessage([&] { w.AddOperationDemonstration("hammer", "G", second); }),
            "the catalogue has no object \"hammer\", expected one of \"bottle\"");
  const std::vector<ProcessStep> far = {{"G", "L7"}};
  EXPECT_EQ(InvalidArgumentMessage([&] { w.AddProcess("bottle", far, "x", second, {}); }),
            "the workbench has no area \"L7\", expected one of \"L1\", \"L2\"");
  EXPECT_THROW(w.AddProcess("bottle", ProcessSteps(), "a~b", second, {}), InvalidArgument);
  EXPECT_THROW(w.AddProcess("bottle", ProcessSteps(), "x", second, {{"Q", "", 0, 1}}),
               InvalidArgument);
  Demonstration bad_id = second;
  bad_id.id = "a/b";
  EXPECT_THROW(w.AddOperationDemonstration("bottle", "G", bad_id), InvalidArgument);
  Demonstration other_streams = second;
  other_streams.streams.pop_back();
  EXPECT_EQ(
      InvalidArgumentMessage([&] { w.AddOperationDemonstration("bottle", "G", other_streams); }),
      "demonstration \"bottle-G-s1-001\": streams glove(bend_thumb,bend_index,bend_middle,"
      "bend_ring,bend_little,press_thumb,press_index,press_middle,press_ring,press_little,"
      "quat_w,quat_x,quat_y,quat_z), expected the streams of the first recording "
      "glove(bend_thumb,bend_index,bend_middle,bend_ring,bend_little,press_thumb,press_"
      "index,press_middle,press_ring,press_little,quat_w,quat_x,quat_y,quat_z) "
      "tracker(pos_x,pos_y,pos_z) (one dataset.json indexes them all)");
  // The same process folder twice.
  w.AddProcess("bottle", ProcessSteps(), "x", second, ProcessTruth());
  const Demonstration f = Synthetic("bottle-proc-2", "s1");
  APPRENTICE_EXPECT_THROW_WITH(w.AddProcess("bottle", ProcessSteps(), "x", f, ProcessTruth()),
                               InvalidArgument,
                               "folder bottle/processes/G@L1-P@L2~x is already used");
  // A failure in extraction (a channel without values) undoes the batch.
  Demonstration empty_channel = Synthetic("bottle-G-s9-000", "s9");
  FrameMatrix tracker = empty_channel.stream("tracker").frames();
  tracker.col(0).setConstant(std::nan(""));
  empty_channel.streams[1].second =
      TimeSeries::WithTimestamps(tracker, empty_channel.stream("tracker").channels(),
                                 empty_channel.stream("tracker").timestamps());
  const Demonstration fine = Synthetic("bottle-G-s9-001", "s9");
  const std::vector<WriterRecording> batch = {{.raw = &fine, .operation = "G"},
                                              {.raw = &empty_channel, .operation = "G"}};
  EXPECT_THROW(w.Add("bottle", batch), InputError);
  EXPECT_FALSE(fs::exists(tmp / "is.partial/bottle/G/demonstrations/bottle-G-s9-001"));
  EXPECT_EQ(w.size(), 2);
  w.AddOperationDemonstration("bottle", "G", fine);  // its id is still free
  EXPECT_EQ(w.size(), 3);
  w.Commit();
  EXPECT_EQ(io::LoadDataset(tmp / "is").size(), 3u);
}

}  // namespace
}  // namespace apprentice::pbd
