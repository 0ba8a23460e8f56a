// SPDX-License-Identifier: Apache-2.0
// Tests of pbd/recording_files.cc: the primitive files, hand.csv, truth.json,
// recording.json and whole recording folders.
#include "apprentice/pbd/information_system.h"

#include "information_system_fixtures.h"

namespace apprentice::pbd {
namespace {

using namespace fixtures;

TEST(PrimitiveFile, ExactText) {
  const LabelVocabulary v = primitives::VariableVocabulary("hand_gesture");
  const SymbolSequence s{.symbols = {0, 2, 1}, .times = {0, 0.15, 0.44999999999999996}};
  EXPECT_EQ(FormatPrimitiveFile(s, v),
            "time,symbol\n0,none\n0.15,closing\n0.44999999999999996,opening\n");
}

TEST(PrimitiveFile, EveryVariablesWholeVocabularyRoundTrips) {
  const primitives::StreamOptions streams;
  bool saw_space = false;
  bool saw_colon = false;
  for (const auto& variable : RecordingVariables()) {
    const LabelVocabulary v = PrimitiveFileVocabulary(variable, streams);
    ASSERT_GT(v.size(), 1) << variable;
    SymbolSequence s;
    for (int32_t id = 0; id < v.size(); ++id) {
      s.symbols.push_back(id);
      // Steps of 0.15 s as the extractor times them, with repeats (demo_long
      // has simultaneous changes).
      s.times.push_back(0.15 * (id / 3));
      saw_space = saw_space || v.Name(id).find(' ') != std::string::npos;
      saw_colon = saw_colon || v.Name(id).find(':') != std::string::npos;
    }
    const std::string text = FormatPrimitiveFile(s, v);
    const SymbolSequence back = ParsePrimitiveFile(text, variable + ".csv", v);
    EXPECT_EQ(back.symbols, s.symbols) << variable;
    EXPECT_EQ(back.times, s.times) << variable;
  }
  EXPECT_TRUE(saw_space);  // hand_xyz "+x -y"
  EXPECT_TRUE(saw_colon);  // demo_long "hand_z:+z_long"
}

TEST(PrimitiveFile, AwkwardTimesRoundTripBitExactly) {
  const LabelVocabulary v = primitives::VariableVocabulary("hand_contact");
  const SymbolSequence s{.symbols = {0, 1, 0, 1, 0},
                         .times = {-0.0, 4.9e-324, 0.1 + 0.2, 1e16, 1e16}};
  const SymbolSequence back = ParsePrimitiveFile(FormatPrimitiveFile(s, v), "f.csv", v);
  ASSERT_EQ(back.times.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(std::signbit(back.times[i]), std::signbit(s.times[i]));
    EXPECT_EQ(back.times[i], s.times[i]);
  }
}

TEST(PrimitiveFile, ToleratesCrlfBomBlanksAndTrailingEmptyLines) {
  const LabelVocabulary v = primitives::VariableVocabulary("hand_gesture");
  const SymbolSequence s = ParsePrimitiveFile(
      "\xEF\xBB\xBFtime,symbol\r\n0, none \r\n0.15,\"closing\"\r\n0.15,opening\r\n\r\n  \n",
      "f.csv", v);
  EXPECT_EQ(s.symbols, (std::vector<int32_t>{0, 2, 1}));
  EXPECT_EQ(s.times, (std::vector<double>{0, 0.15, 0.15}));
  // Header only: an empty sequence; no final line end: fine.
  EXPECT_EQ(ParsePrimitiveFile("time,symbol", "f.csv", v).size(), 0u);
  EXPECT_EQ(ParsePrimitiveFile("time,symbol\n1,none", "f.csv", v).size(), 1u);
}

std::string PrimitiveError(const std::string& text, const std::string& variable = "hand_z") {
  const LabelVocabulary v = primitives::VariableVocabulary(variable);
  return MessageOf<InputError>([&] { (void)ParsePrimitiveFile(text, "f.csv", v); });
}

TEST(PrimitiveFile, MalformedFilesAreLocated) {
  EXPECT_EQ(PrimitiveError(""), "f.csv:1:1: empty file, expected the header row \"time,symbol\"");
  EXPECT_EQ(PrimitiveError("\n\r\n  \n"),
            "f.csv:1:1: empty file, expected the header row \"time,symbol\"");
  EXPECT_EQ(PrimitiveError("\ntime,symbol\n"),
            "f.csv:1:1: expected the header row \"time,symbol\", found an empty line");
  EXPECT_EQ(PrimitiveError("time,sym\n"),
            "f.csv:1:6: expected the header field \"symbol\", found \"sym\"");
  EXPECT_EQ(PrimitiveError("Time,symbol\n"),
            "f.csv:1:1: expected the header field \"time\", found \"Time\"");
  EXPECT_EQ(PrimitiveError("time\n"), "f.csv:1:5: expected 2 header fields (time,symbol), found 1");
  EXPECT_EQ(PrimitiveError("time,symbol,x\n"),
            "f.csv:1:13: expected 2 header fields (time,symbol), found 3");
  EXPECT_EQ(PrimitiveError("time,symbol\n0\n"),
            "f.csv:2:2: expected 2 fields (time,symbol), found 1");
  EXPECT_EQ(PrimitiveError("time,symbol\r\n0,none,x\r\n"),
            "f.csv:2:8: expected 2 fields (time,symbol), found 3");
  EXPECT_EQ(PrimitiveError("time,symbol\nabc,none\n"),
            "f.csv:2:1: expected a time in seconds, found \"abc\"");
  EXPECT_EQ(PrimitiveError("time,symbol\n0.1x,none\n"),  // trailing garbage in a field
            "f.csv:2:1: expected a time in seconds, found \"0.1x\"");
  EXPECT_EQ(PrimitiveError("time,symbol\n,none\n"),
            "f.csv:2:1: expected a time in seconds, found an empty field");
  EXPECT_EQ(PrimitiveError("time,symbol\ninf,none\n"),
            "f.csv:2:1: expected a time in seconds (finite), found \"inf\"");
  EXPECT_EQ(PrimitiveError("time,symbol\n0,none\nnan,none\n"),
            "f.csv:3:1: expected a time in seconds (finite), found \"nan\"");
  EXPECT_EQ(PrimitiveError("time,symbol\n1e999,none\n"),
            "f.csv:2:1: expected a time in seconds within the range of a double, found \"1e999\"");
  EXPECT_EQ(PrimitiveError("time,symbol\n1,none\n0.5,+z_long\n"),
            "f.csv:3:1: expected a time ≥ 1 (times are non-decreasing), found \"0.5\"");
  EXPECT_EQ(PrimitiveError("time,symbol\n0,\n"),
            "f.csv:2:3: expected a symbol name, found an empty field");
  // Edit distances from "+z_lon" (hand-computed): +z_long 1, -z_long 2,
  // +z_short 4, then -z_short and none 5, +z_fast_long 6.
  EXPECT_EQ(PrimitiveError("time,symbol\n0,none\n0.15,+z_lon\n"),
            "f.csv:3:6: expected a symbol of the variable's vocabulary (9 symbols; the closest: "
            "\"+z_long\", \"-z_long\", \"+z_short\"), found \"+z_lon\"");
  EXPECT_EQ(PrimitiveError("time,symbol\n0,none\n\n0.3,none\n"),
            "f.csv:3:1: expected a row time,symbol (blank lines may only end the file), found an "
            "empty line");
  EXPECT_EQ(PrimitiveError("time,symbol\n0,none\n0.1,+z_long\"x\n"),
            "f.csv:3:5: expected a symbol of the variable's vocabulary (9 symbols; the closest: "
            "\"+z_long\", \"-z_long\", \"+z_short\"), found \"+z_long\\\"x\"");
  EXPECT_THAT(PrimitiveError("time,symbol\n0,\"none\"x\n"), ::testing::StartsWith("f.csv:2:"));
  EXPECT_THAT(PrimitiveError("time,symbol\n0,n\xE9\n"),
              ::testing::StartsWith("f.csv:2:4: invalid UTF-8"));
  EXPECT_THAT(PrimitiveError(std::string("time,symbol\n0,no\0ne\n", 20)),
              ::testing::StartsWith("f.csv:2:5: NUL byte"));
}

TEST(PrimitiveFile, WriterRefusesWhatWouldNotReadBack) {
  const LabelVocabulary v = primitives::VariableVocabulary("hand_contact");
  EXPECT_EQ(InvalidArgumentMessage([&] {
              (void)FormatPrimitiveFile({.symbols = {0, 1}, .times = {1, 0.5}}, v);
            }),
            "primitive sequence: time 0.5 at position 1, expected finite non-decreasing times");
  EXPECT_THROW((void)FormatPrimitiveFile({.symbols = {0}, .times = {NAN}}, v), InvalidArgument);
  EXPECT_EQ(
      InvalidArgumentMessage([&] { (void)FormatPrimitiveFile({.symbols = {2}, .times = {0}}, v); }),
      "primitive sequence: symbol id 2 at position 0, expected an id in [0, 2)");
  EXPECT_THROW((void)FormatPrimitiveFile({.symbols = {0}, .times = {}}, v), InvalidArgument);
  const LabelVocabulary comma({"a,b", " c", "d\"", "ok"});
  for (int32_t id = 0; id < 3; ++id) {
    EXPECT_THROW((void)FormatPrimitiveFile({.symbols = {id}, .times = {0}}, comma),
                 InvalidArgument);
  }
  EXPECT_EQ(FormatPrimitiveFile({.symbols = {3}, .times = {0}}, comma), "time,symbol\n0,ok\n");
}

TEST(PrimitiveFile, VocabularyOfDemoLongFollowsTheConfiguration) {
  primitives::StreamOptions streams;
  streams.demo_long_variables = {"hand_z", "hand_contact"};
  const LabelVocabulary v = PrimitiveFileVocabulary("demo_long", streams);
  EXPECT_EQ(v.size(), 9 + 2);  // hand_z's 9 symbols and hand_contact's 2
  EXPECT_EQ(v.Name(9), "hand_contact:none");
  EXPECT_EQ(PrimitiveFileVocabulary("hand_z", streams).size(), 9);
  EXPECT_THROW((void)PrimitiveFileVocabulary("hand_q", streams), InvalidArgument);
  EXPECT_EQ(RecordingVariables().size(), primitives::VariableNames().size() + 1);
  EXPECT_EQ(RecordingVariables().back(), "demo_long");
}

// ---------------------------------------------------------------------------
// hand.csv, truth.json, recording.json

TEST(HandFile, RoundTripsBitExactly) {
  const std::vector<double> times = {0, 0.15, 0.30000000000000004};
  const std::vector<Eigen::Vector3d> positions = {
      {0.1 + 0.2, -0.0, 1e-310}, {1, 2, 3}, {-1.5e300, 0.5, 2.0 / 3.0}};
  const std::string text = FormatHandFile(times, positions);
  EXPECT_EQ(text.substr(0, 36), "time,x,y,z\n0,0.30000000000000004,-0,");
  const HandTrack back = ParseHandFile(text, "hand.csv");
  EXPECT_EQ(back.times, times);
  EXPECT_EQ(back.positions, positions);
  EXPECT_TRUE(std::signbit(back.positions[0].y()));
}

TEST(HandFile, MalformedFilesAreLocated) {
  auto error = [](const std::string& text) {
    return MessageOf<InputError>([&] { (void)ParseHandFile(text, "h.csv"); });
  };
  EXPECT_EQ(error(""), "h.csv:1:1: empty file, expected the header row \"time,x,y,z\"");
  EXPECT_EQ(error("time,x,y\n"), "h.csv:1:9: expected 4 header fields (time,x,y,z), found 3");
  EXPECT_EQ(error("time,x,z,y\n"), "h.csv:1:8: expected the header field \"y\", found \"z\"");
  EXPECT_EQ(error("time,x,y,z\n0,1,,3\n"),
            "h.csv:2:5: expected a coordinate in metres, found an empty field");
  EXPECT_EQ(error("time,x,y,z\n0,1,2,nan\n"),
            "h.csv:2:7: expected a coordinate in metres (finite), found \"nan\"");
  EXPECT_EQ(error("time,x,y,z\n0,1,2,3\n0,1,2,3\n"),
            "h.csv:3:1: expected a time after 0 (strictly increasing), found \"0\"");
  EXPECT_EQ(error("time,x,y,z\n0,1,2\n"), "h.csv:2:6: expected 4 fields (time,x,y,z), found 3");
  EXPECT_THROW((void)FormatHandFile(std::vector<double>{0, 0},
                                    std::vector<Eigen::Vector3d>(2, Eigen::Vector3d::Zero())),
               InvalidArgument);
  EXPECT_THROW(
      (void)FormatHandFile(std::vector<double>{0}, std::vector<Eigen::Vector3d>{{NAN, 0, 0}}),
      InvalidArgument);
}

TEST(TruthFile, RoundTripsAndIsLocated) {
  const std::vector<TruthSegment> truth = {{"G", "L1", 0.25, 1.5}, {"PW", "", 1.5, 1.5}};
  const std::string text = FormatTruthFile(truth);
  EXPECT_EQ(ParseTruthFile(text, "t.json"), truth);
  EXPECT_EQ(ParseTruthFile(FormatTruthFile({}), "t.json"), std::vector<TruthSegment>{});
  auto error = [&](auto edit) {
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(text);
    edit(j);
    return MessageOf<InputError>([&] { (void)ParseTruthFile(j.dump(), "t.json"); });
  };
  using J = nlohmann::ordered_json;
  EXPECT_EQ(error([](J& j) { j["format"] = "x"; }),
            "t.json:/format: expected \"apprentice-pbd-truth\", found \"x\"");
  EXPECT_EQ(error([](J& j) { j["version"] = 9; }),
            "t.json:/version: truth format version 9 is newer than this build of apprentice reads "
            "(up to 1); upgrade apprentice");
  EXPECT_EQ(error([](J& j) { j["segments"][1]["end_s"] = 1; }),
            "t.json:/segments/1/end_s: expected an end ≥ the start 1.5, found 1");
  EXPECT_EQ(error([](J& j) { j["segments"][1]["start_s"] = 0.1; }),
            "t.json:/segments/1/start_s: expected a start ≥ the previous segment's (0.25), found "
            "0.1");
  EXPECT_EQ(error([](J& j) { j["segments"][0]["operation"] = "G-P"; }),
            "t.json:/segments/0/operation: expected an operation code of letters, digits and '_', "
            "found \"G-P\"");
  EXPECT_EQ(error([](J& j) { j["segments"][0]["location"] = "L 1"; }),
            "t.json:/segments/0/location: expected an area name of letters, digits and '_' (or "
            "\"\"), found \"L 1\"");
  EXPECT_EQ(error([](J& j) { j["segments"][0]["extra"] = 1; }),
            "t.json:/segments/0/extra: unknown member \"extra\", expected one of \"operation\", "
            "\"location\", \"start_s\", \"end_s\"");
  EXPECT_THROW((void)FormatTruthFile(std::vector<TruthSegment>{{"G", "", 1, 0}}), InvalidArgument);
  EXPECT_THROW((void)FormatTruthFile(std::vector<TruthSegment>{{"", "", 0, 1}}), InvalidArgument);
}

TEST(RecordingInfo, RoundTripsAndIsLocated) {
  const RecordingInfo info{.id = "d-1",
                           .subject = "s3",
                           .start_s = 0.1,
                           .end_s = 2.95,
                           .metadata = {{"object", "bottle"}, {"process", "G-P"}}};
  const std::string text = FormatRecordingInfo(info);
  EXPECT_EQ(ParseRecordingInfo(text, "r.json"), info);
  EXPECT_EQ(MessageOf<InputError>([] {
              (void)ParseRecordingInfo(
                  R"({"format": "apprentice-pbd-recording", "version": 1, "id": "", "subject": "",
                      "start_s": 0, "end_s": 1, "metadata": {}})",
                  "r.json");
            }),
            "r.json:/id: expected a non-empty string, found \"\"");
  EXPECT_EQ(MessageOf<InputError>([] {
              (void)ParseRecordingInfo(
                  R"({"format": "apprentice-pbd-recording", "version": 1, "id": "a", "subject": "",
                      "start_s": 0, "end_s": 1, "metadata": {"trial": 3}})",
                  "r.json");
            }),
            "r.json:/metadata/trial: expected a string, found the number 3");
  EXPECT_THROW((void)FormatRecordingInfo({.id = "a", .start_s = 2, .end_s = 1}), InvalidArgument);
}

// ---------------------------------------------------------------------------
// Recording folders

TEST(RecordingFolder, ReadBackEqualsToRecording) {
  TempDir tmp;
  const Demonstration d = Synthetic("demo-1", "s4");
  const primitives::PrimitiveConfig config;
  WriteRecordingFolder(tmp / "r", d, ProcessTruth(), config);
  const PrimitiveRecording expected = Expected(d);
  // The synthetic motion must give every variable more than its first symbol,
  // or the comparison below would test little.
  EXPECT_GT(expected.variable("hand_xyz").size(), 1u);
  EXPECT_GT(expected.variable("finger_bending").size(), 1u);
  EXPECT_GT(expected.variable("demo_long").size(), 5u);
  ExpectSameRecording(ReadRecordingFolder(tmp / "r", RecordingVariables(), config), expected);

  // The other files: raw streams (NaN of the dropped frame as "nan"), truth.
  EXPECT_EQ(ReadTruthFile(tmp / "r/truth.json"), ProcessTruth());
  const std::string tracker = ReadText(tmp / "r/tracker.csv");
  EXPECT_EQ(tracker.substr(0, 22), "time,pos_x,pos_y,pos_z");
  EXPECT_NE(tracker.find("\n0.8,nan,nan,nan\n"), std::string::npos);
  EXPECT_EQ(io::ReadTimeSeriesCsv(tmp / "r/glove.csv").frames(), d.stream("glove").frames());
  const RecordingInfo info = ReadRecordingInfo(tmp / "r/recording.json");
  EXPECT_EQ(info.metadata, d.metadata);
  EXPECT_EQ(info.subject, "s4");

  // Only the variables asked for.
  const std::vector<std::string> two = {"hand_z", "demo_short"};
  const PrimitiveRecording some = ReadRecordingFolder(tmp / "r", two, config);
  EXPECT_EQ(some.variables.size(), 2u);
  EXPECT_EQ(some.variable("hand_z").symbols, expected.variable("hand_z").symbols);
}

TEST(RecordingFolder, CarriesTheVariantOfItsMetadata) {
  // recording.json's metadata "variant" names the object's size the
  // actuation point uses (ObjectSpec::LengthFor); without it, "".
  TempDir tmp;
  const primitives::PrimitiveConfig config;
  Demonstration d = Synthetic("demo-1", "s4");
  WriteRecordingFolder(tmp / "plain", d, ProcessTruth(), config);
  d.metadata["variant"] = "small";
  WriteRecordingFolder(tmp / "small", d, ProcessTruth(), config);
  EXPECT_EQ(ReadRecordingFolder(tmp / "plain", RecordingVariables(), config).variant, "");
  EXPECT_EQ(ReadRecordingFolder(tmp / "small", RecordingVariables(), config).variant, "small");
}

TEST(RecordingFolder, ReadingReportsEveryBadFile) {
  TempDir tmp;
  const primitives::PrimitiveConfig config;
  WriteRecordingFolder(tmp / "r", Synthetic("d", ""), {}, config);
  fs::remove(tmp / "r/hand_z.csv");
  WriteText(tmp / "r/hand.csv", "time,x,y\n");
  const auto diags =
      Diagnostics([&] { (void)ReadRecordingFolder(tmp / "r", RecordingVariables(), config); });
  ASSERT_EQ(diags.size(), 2u);
  EXPECT_EQ(diags[0], tmp / "r/hand_z.csv" + ": cannot read the file: No such file or directory");
  EXPECT_EQ(diags[1], tmp / "r/hand.csv" + ":1:9: expected 4 header fields (time,x,y,z), found 3");
  const std::vector<std::string> unknown = {"hand_q"};
  EXPECT_THROW((void)ReadRecordingFolder(tmp / "r", unknown, config), InvalidArgument);
}

TEST(RecordingFolder, RefusesStreamNamesThatWouldClash) {
  TempDir tmp;
  Demonstration d = Synthetic("d", "");
  d.streams[1].first = "hand";
  EXPECT_EQ(InvalidArgumentMessage([&] { WriteRecordingFolder(tmp / "r", d, {}, {}); }),
            "demonstration \"d\": stream \"hand\": expected a plain file name (letters, digits, "
            "'_', '-', '.') other than \"hand\", \"truth\", \"recording\" and the primitive "
            "variables");
  d.streams[1].first = "../x";
  EXPECT_THROW(WriteRecordingFolder(tmp / "r", d, {}, {}), InvalidArgument);
  EXPECT_FALSE(fs::exists(tmp / "r"));  // nothing written
}

// ---------------------------------------------------------------------------
// Writer and OpenInformationSystem

}  // namespace
}  // namespace apprentice::pbd
