// SPDX-License-Identifier: Apache-2.0
// Tests of pbd/information_system.cc (OpenInformationSystem): every malformed
// layout is reported, all problems at once.
#include "apprentice/pbd/information_system.h"

#include "apprentice/io/json.h"
#include "information_system_fixtures.h"

namespace apprentice::pbd {
namespace {

using namespace fixtures;

// ---------------------------------------------------------------------------
// Malformed layouts

class MalformedLayout : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = tmp_ / "is";
    BuildTree(root_);
  }
  std::string Path(const std::string& rel) const { return root_ + "/" + rel; }
  std::vector<std::string> Problems() const {
    return Diagnostics([&] { (void)OpenInformationSystem(root_); });
  }
  TempDir tmp_;
  std::string root_;
};

TEST_F(MalformedLayout, RecordingOfAVariantTheObjectLacks) {
  // recording.json's metadata "variant" must name one of object.json's
  // variants (ObjectSpec::LengthFor), checked when the tree is opened.
  const std::string info = Path("bottle/processes/G@L1-P@L2~s1-000/recording.json");
  nlohmann::json j = nlohmann::json::parse(ReadText(info));
  j["metadata"]["variant"] = "small";
  std::ofstream(info, std::ios::binary) << j.dump(2);
  EXPECT_EQ(Problems(), std::vector<std::string>{
                            info + ":/metadata/variant: object \"bottle\" has no variants, found "
                                   "variant \"small\" (recording.json metadata \"variant\"); "
                                   "expected none, or list the variants in object.json"});
  ObjectSpec spec = ObjectFromJson(ReadText(Path("bottle/object.json")), "object.json");
  spec.variants = {{"big", 0.3}, {"small", 0.2}};
  std::ofstream(Path("bottle/object.json"), std::ios::binary) << io::DumpJson(ToJson(spec));
  const InformationSystem system = OpenInformationSystem(root_);
  const ObjectEntry& bottle = system.object("bottle");
  EXPECT_EQ(bottle.spec.variants, spec.variants);
  EXPECT_EQ(system.ReadRecording(bottle.processes.at(0).recording, RecordingVariables()).variant,
            "small");
}

TEST_F(MalformedLayout, MissingObjectJson) {
  fs::remove(Path("bottle/object.json"));
  EXPECT_EQ(Problems(), std::vector<std::string>{
                            Path("bottle/object.json") +
                            ": does not exist, expected the specification of object \"bottle\" "
                            "(its operations and processes)"});
}

TEST_F(MalformedLayout, OperationFolderNotInObjectJson) {
  fs::create_directories(Path("bottle/PW/demonstrations"));
  EXPECT_EQ(Problems(), std::vector<std::string>{
                            Path("bottle/PW") +
                            ": folder \"PW\" is not an operation of object.json, expected one of "
                            "\"G\", \"P\" (or \"configuration\", \"processes\")"});
}

TEST_F(MalformedLayout, ListedOperationFolderMissing) {
  fs::remove_all(Path("bottle/P"));
  EXPECT_EQ(Problems(),
            std::vector<std::string>{Path("bottle/P") +
                                     ": does not exist, expected the folder of operation \"P\" "
                                     "(object.json lists it)"});
}

TEST_F(MalformedLayout, ProcessFolderNameDoesNotParse) {
  fs::rename(Path("bottle/processes/G@L1-P@L2~s1-000"), Path("bottle/processes/G@@L1~s1"));
  EXPECT_EQ(Problems(), std::vector<std::string>{
                            Path("bottle/processes/G@@L1~s1") +
                            ": process folder name \"G@@L1~s1\": expected an area name (letters, "
                            "digits, '_') after '@' at character 3, found \"@\" (names are "
                            "OP@AREA-OP@AREA…~SUFFIX, e.g. G@L1-PW@L3-P@L2~s2-007)"});
}

TEST_F(MalformedLayout, ProcessFolderNamesUnknownOperationsAndAreas) {
  fs::rename(Path("bottle/processes/G@L1-P@L2~s1-000"), Path("bottle/processes/G@L9-Q@L2~s1"));
  EXPECT_EQ(Problems(),
            (std::vector<std::string>{
                Path("bottle/processes/G@L9-Q@L2~s1") +
                    ": step 1 names area \"L9\", expected one of the workbench's areas \"L1\", "
                    "\"L2\"",
                Path("bottle/processes/G@L9-Q@L2~s1") +
                    ": step 2 names operation \"Q\", expected one of the object's codes \"G\", "
                    "\"P\""}));
}

TEST_F(MalformedLayout, DemonstrationMissingAPrimitiveFile) {
  const std::string demo = "bottle/G/demonstrations/bottle-G-s2-001/";
  fs::remove(Path(demo + "hand_z.csv"));
  fs::remove(Path(demo + "demo_long.csv"));
  EXPECT_EQ(Problems(),
            (std::vector<std::string>{
                Path(demo + "hand_z.csv") +
                    ": does not exist, expected the primitive file of variable \"hand_z\"",
                Path(demo + "demo_long.csv") +
                    ": does not exist, expected the primitive file of variable \"demo_long\""}));
}

TEST_F(MalformedLayout, UnknownFormatOrNewerVersion) {
  const std::string index = Path("information-system.json");
  const std::string text = ReadText(index);
  std::string wrong = text;
  wrong.replace(wrong.find("apprentice-pbd"), 14, "apprentice-xyz");
  WriteText(index, wrong);
  EXPECT_EQ(Problems(),
            std::vector<std::string>{
                index + ":/format: expected \"apprentice-pbd\", found \"apprentice-xyz\""});
  std::string newer = text;
  newer.replace(newer.find("\"version\": 1"), 12, "\"version\": 2");
  WriteText(index, newer);
  EXPECT_EQ(Problems(),
            std::vector<std::string>{
                index + ":/version: information system format version 2 is newer than "
                        "this build of apprentice reads (up to 1); upgrade apprentice"});
  const std::string recording = Path("bottle/P/demonstrations/bottle-P-s1-000/recording.json");
  WriteText(index, text);
  WriteText(recording, "{\"format\": \"apprentice-pbd-recording\", \"version\": 5}");
  EXPECT_EQ(Problems(), std::vector<std::string>{
                            recording + ":/version: recording format version 5 is newer than this "
                                        "build of apprentice reads (up to 1); upgrade apprentice"});
}

TEST_F(MalformedLayout, EveryProblemIsCollected) {
  fs::remove(Path("workbench.json"));
  fs::create_directories(Path("hammer"));
  WriteText(Path("bottle/P/calibration.json"),
            "{\"format\": \"apprentice-pbd-calibration\", \"version\": 1, \"operation\": \"P\", "
            "\"calibration\": [0, 0, -0.5], \"object_length_m\": 0.25}");
  fs::remove(Path("bottle/G/demonstrations/bottle-G-s1-000/recording.json"));
  EXPECT_EQ(Problems(),
            (std::vector<std::string>{
                Path("workbench.json") + ": does not exist, expected the workbench (its location "
                                         "areas)",
                Path("hammer") + ": folder \"hammer\" is not an object of information-system.json, "
                                 "expected one of \"bottle\"",
                Path("bottle/G/demonstrations/bottle-G-s1-000/recording.json") +
                    ": does not exist, expected the recording's id, subject and time span",
                Path("bottle/P/calibration.json") +
                    ":/calibration: expected the calibration of operation \"P\" in object.json "
                    "[0, 0, -0.4], found [0, 0, -0.5]; edit both files together"}));
}

TEST_F(MalformedLayout, ObjectJsonNamingAnotherObject) {
  const std::string path = Path("bottle/object.json");
  std::string text = ReadText(path);
  text.replace(text.find("\"bottle\""), 8, "\"flask\"");
  WriteText(path, text);
  EXPECT_EQ(Problems(), std::vector<std::string>{
                            path + ": names object \"flask\", expected \"bottle\" (its folder's "
                                   "name)"});
}

TEST_F(MalformedLayout, DuplicateIdsAndMissingRoot) {
  fs::copy(Path("bottle/G/demonstrations/bottle-G-s1-000"), Path("bottle/G/demonstrations/copy"),
           fs::copy_options::recursive);
  EXPECT_EQ(Problems(),
            std::vector<std::string>{Path("bottle/G/demonstrations/copy/recording.json") +
                                     ": demonstration id \"bottle-G-s1-000\" is also the id of " +
                                     Path("bottle/G/demonstrations/bottle-G-s1-000") +
                                     ", expected unique ids"});
  EXPECT_EQ(MessageOf<InputError>([&] { (void)OpenInformationSystem(tmp_ / "none"); }),
            tmp_ / "none" +
                ": no such folder, expected an information system (a folder with "
                "information-system.json, written by `apprentice pbd generate`)");
}

}  // namespace
}  // namespace apprentice::pbd
