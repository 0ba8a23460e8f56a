// SPDX-License-Identifier: Apache-2.0
// pbd/import.h: an information system exported as a dataset and imported
// back is the same tree (but truth.json's times and the generator), and the
// import's decisions (process or demonstration, locations, suffixes) and
// refusals. The CLI round trip on generated data is tests/cli/pbd_import_cli_test.sh.
#include "apprentice/pbd/import.h"

#include "information_system_fixtures.h"

namespace apprentice::pbd {
namespace {

using namespace fixtures;

// Exports the fixture tree to `tmp/ex`, lets `edit` change its dataset.json,
// and imports it into `tmp/<name>/is`.
template <class Edit>
std::string ExportAndImport(const TempDir& tmp, const std::string& name, Edit edit) {
  const std::string root = tmp / "is";
  const std::string ex = tmp / (name + "-ex");
  if (!fs::exists(root)) BuildTree(root);
  (void)ExportInformationSystem(root, ex);
  io::DatasetIndex index = io::ReadDatasetIndex(ex);
  edit(index);
  fs::create_directories(tmp / name);
  const std::string out = tmp / (name + "/is");
  const Catalogue catalogue =
      CatalogueFromJson(ReadText(ex + "/catalogue.json"), ex + "/catalogue.json");
  (void)ImportInformationSystem(out, ex, index, catalogue, {},
                                {.index_file = ex + "/dataset.json"});
  return out;
}

TEST(Import, TheExportComesBackAsTheSameTree) {
  TempDir tmp;
  const std::string root = tmp / "is";
  BuildTree(root);
  const ImportSummary s = ExportInformationSystem(root, tmp / "ex");
  EXPECT_EQ(s.objects, 1);
  EXPECT_EQ(s.operation_demonstrations, 3);
  EXPECT_EQ(s.processes, 1);
  EXPECT_FALSE(fs::exists(tmp / "ex.partial"));
  const std::string back = ExportAndImport(tmp, "back", [](io::DatasetIndex&) {});
  auto a = TreeContents(root);
  auto b = TreeContents(back);
  for (auto* tree : {&a, &b}) tree->erase(std::string(kInformationSystemFile));
  // truth.json: times at the frames (50 Hz here) instead of the writer's.
  for (auto it = a.begin(); it != a.end();) {
    it = it->first.ends_with("truth.json") ? a.erase(it) : std::next(it);
  }
  for (auto it = b.begin(); it != b.end();) {
    it = it->first.ends_with("truth.json") ? b.erase(it) : std::next(it);
  }
  EXPECT_EQ(a, b);
  const std::vector<TruthSegment> truth =
      ReadTruthFile(back + "/bottle/processes/G@L1-P@L2~s1-000/truth.json");
  ASSERT_EQ(truth.size(), 2u);
  EXPECT_EQ(truth[0].location, "L1");
  EXPECT_EQ(truth[1].start_s, 1.3);  // frame 65 of 50 Hz
  EXPECT_EQ(truth[1].end_s, 3.0);    // the recording's end
}

TEST(Import, ProcessesLocationsAndSuffixes) {
  TempDir tmp;
  // No metadata "process", no location level: the two-segment recording is a
  // process named by its segments, located by metadata "locations".
  const std::string a = ExportAndImport(tmp, "a", [](io::DatasetIndex& index) {
    index.levels.erase("location");
    for (auto& d : index.demonstrations) {
      d.labels.erase("location");
      d.metadata.erase("process");
    }
  });
  EXPECT_TRUE(fs::is_directory(a + "/bottle/processes/G@L1-P@L2~s1-000"));
  // Without them the locations are unknown; an id that is no suffix is made one.
  const std::string b = ExportAndImport(tmp, "b", [](io::DatasetIndex& index) {
    index.levels.erase("location");
    for (auto& d : index.demonstrations) {
      d.labels.erase("location");
      d.metadata.erase("locations");
      if (d.metadata.contains("process")) d.id = "bottle-proc-s1.000";
    }
  });
  EXPECT_TRUE(fs::is_directory(b + "/bottle/processes/G-P~s1_000"));
}

TEST(Import, EveryProblemIsReportedAndNothingWritten) {
  TempDir tmp;
  const auto problems = Diagnostics([&] {
    (void)ExportAndImport(tmp, "bad", [](io::DatasetIndex& index) {
      index.demonstrations[0].metadata["object"] = "teapot";
      index.demonstrations[1].metadata.erase("object");
      index.demonstrations[3].metadata["process"] = "P-G";
    });
  });
  const std::string index = tmp / "bad-ex/dataset.json";
  EXPECT_THAT(problems,
              ::testing::ElementsAre(
                  index + ":/demonstrations/0/metadata/object: object \"teapot\" is not in the "
                          "catalogue, expected one of \"bottle\"",
                  ::testing::StartsWith(index + ":/demonstrations/1/metadata: no metadata "
                                                "\"object\""),
                  index + ":/demonstrations/3/metadata/process: process \"P-G\" is not one of "
                          "object \"bottle\"'s processes, expected one of \"G-P\""));
  EXPECT_FALSE(fs::exists(tmp / "bad/is"));
  EXPECT_FALSE(fs::exists(tmp / "bad/is.partial"));
}

TEST(Export, RefusesATreeWithoutRecordingsAndAnExistingFolder) {
  TempDir tmp;
  auto w = InformationSystemWriter::Create(tmp / "empty", Tiny(), {});
  w.Commit();
  EXPECT_THAT(
      MessageOf<InputError>([&] { (void)ExportInformationSystem(tmp / "empty", tmp / "x"); }),
      ::testing::HasSubstr("the information system has no recordings"));
  EXPECT_FALSE(fs::exists(tmp / "x"));
  BuildTree(tmp / "is");
  fs::create_directories(tmp / "full");
  WriteText(tmp / "full/f", "x");
  EXPECT_THROW((void)ExportInformationSystem(tmp / "is", tmp / "full"), InvalidArgument);
}

}  // namespace
}  // namespace apprentice::pbd
