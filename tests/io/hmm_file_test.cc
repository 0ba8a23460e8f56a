// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/hmm_file.h"
#include "test_util.h"

#include <filesystem>
#include <limits>
#include <string>
#include <variant>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "models/hmm_parameters_fixtures.h"
#include "test_paths.h"

namespace apprentice::io {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using apprentice::testing::MessageOf;
using namespace models;
using namespace models::fixtures;

using ::testing::HasSubstr;
using ::testing::StartsWith;

TEST(HmmModelFileTest, WritingValidatesFirst) {
  HmmParameters h = GoodCategorical();
  h.initial(0) = 0.75;  // sums to 1.25
  EXPECT_THAT(InvalidArgumentMessage([&] { HmmModelToJson(h, TestProvenance()); }),
              HasSubstr("initial row 0 sums to 1.25, expected 1"));
  const std::string path = ::testing::TempDir() + "/apprentice_hmm_invalid.json";
  std::filesystem::remove(path);
  EXPECT_THAT(InvalidArgumentMessage([&] { WriteHmmModel(path, h, TestProvenance()); }),
              HasSubstr("initial row 0 sums to 1.25"));
  EXPECT_FALSE(std::filesystem::exists(path));
}

// ---------------------------------------------------------------------------
// Save / load.

HmmModelFile RoundTrip(const HmmParameters& h, const Provenance& p) {
  return ParseHmmModel(io::DumpJson(HmmModelToJson(h, p)), "m.json");
}

TEST(HmmModelFileTest, RoundTripIsExact) {
  for (const HmmParameters& h : {GoodCategorical(), GoodGaussianWithExit(), AwkwardGaussian()}) {
    HmmModelFile f = RoundTrip(h, TestProvenance());
    EXPECT_EQ(f.header.kind, "hmm");
    EXPECT_EQ(f.header.version, kHmmModelVersion);
    EXPECT_EQ(f.header.provenance, TestProvenance());
    ExpectBitIdentical(h, f.hmm);
  }
  // Spot-check the awkward values, which compare equal only bit for bit.
  HmmModelFile f = RoundTrip(AwkwardGaussian(), TestProvenance());
  const auto& g = std::get<GaussianDiagEmissionParameters>(f.hmm.emission);
  EXPECT_TRUE(std::signbit(g.means(0, 1)));  // -0 stays -0
  EXPECT_EQ(g.means(0, 2), std::numeric_limits<double>::denorm_min());
  EXPECT_EQ(g.means(1, 0), std::numeric_limits<double>::max());
  EXPECT_EQ(g.variances(2, 2), 1.0 + std::numeric_limits<double>::epsilon());
  EXPECT_EQ(f.hmm.state_names[2], "d~e \"quoted\"");
}

TEST(HmmModelFileTest, RoundTripKeepsProvenanceWithoutSeed) {
  Provenance p = TestProvenance();
  p.seed.reset();
  p.command_line = "";
  p.threads = 1;
  HmmModelFile f = RoundTrip(GoodCategorical(), p);
  EXPECT_EQ(f.header.provenance, p);
  EXPECT_EQ(f.header.provenance.seed, std::nullopt);
  // And with the current build's provenance.
  Provenance current = CurrentProvenance("apprentice test", 7, 2);
  EXPECT_EQ(RoundTrip(GoodCategorical(), current).header.provenance, current);
}

TEST(HmmModelFileTest, WritesTheDocumentedMembersInOrder) {
  io::Json j = HmmModelToJson(GoodGaussianWithExit(), TestProvenance());
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"format", "version", "kind", "provenance", "states",
                                            "initial", "transmat", "exit", "emission"}));
  EXPECT_EQ(j["format"], "apprentice-model");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["kind"], "hmm");
  EXPECT_EQ(j["states"], 3);
  EXPECT_EQ(j["emission"]["type"], "gaussian-diag");
  EXPECT_EQ(j["emission"]["dimensions"], 2);
  EXPECT_EQ(j["exit"][2], 0.5);
  io::Json c = HmmModelToJson(GoodCategorical(), TestProvenance());
  EXPECT_EQ(c["emission"]["type"], "categorical");
  EXPECT_EQ(c["emission"]["symbols"], 4);
  EXPECT_EQ(c["state_names"][1], "grasp");
  EXPECT_FALSE(c.contains("exit"));
}

TEST(HmmModelFileTest, WritingTwiceGivesIdenticalBytes) {
  for (const HmmParameters& h : {GoodCategorical(), GoodGaussianWithExit(), AwkwardGaussian()}) {
    const std::string first = io::DumpJson(HmmModelToJson(h, TestProvenance()));
    const std::string second = io::DumpJson(HmmModelToJson(h, TestProvenance()));
    EXPECT_EQ(first, second);
    // Reading and writing again is byte-identical too.
    HmmModelFile f = ParseHmmModel(first, "m.json");
    EXPECT_EQ(io::DumpJson(HmmModelToJson(f.hmm, f.header.provenance)), first);
    EXPECT_EQ(first.back(), '\n');
  }
  // Through files.
  const std::string dir = ::testing::TempDir();
  const std::string a = dir + "/apprentice_hmm_a.json";
  const std::string b = dir + "/apprentice_hmm_b.json";
  WriteHmmModel(a, AwkwardGaussian(), TestProvenance());
  HmmModelFile read = ReadHmmModel(a);
  ExpectBitIdentical(AwkwardGaussian(), read.hmm);
  WriteHmmModel(b, read.hmm, read.header.provenance);
  EXPECT_EQ(io::ReadInputFile(a), io::ReadInputFile(b));
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

// ---------------------------------------------------------------------------
// ParseHmmModel errors. Each case edits a valid model's JSON, parses it as
// "m.json" and checks the located message.

std::string ParseError(const io::Json& j) {
  return MessageOf<InputError>([&] { ParseHmmModel(io::DumpJson(j), "m.json"); });
}

std::string ParseTextError(const std::string& text) {
  return MessageOf<InputError>([&] { ParseHmmModel(text, "m.json"); });
}

io::Json CategoricalJson() { return HmmModelToJson(GoodCategorical(), TestProvenance()); }
io::Json GaussianJson() { return HmmModelToJson(GoodGaussianWithExit(), TestProvenance()); }

TEST(ParseHmmModelTest, AcceptsTheUnmodifiedModels) {
  // The baselines of the error cases below parse, so each error is the edit's.
  EXPECT_EQ(ParseHmmModel(io::DumpJson(CategoricalJson()), "m.json").hmm.num_states(), 3);
  EXPECT_EQ(ParseHmmModel(io::DumpJson(GaussianJson()), "m.json").hmm.exit->size(), 3);
  // null members are absent members.
  io::Json j = CategoricalJson();
  j["exit"] = nullptr;
  j["state_names"] = nullptr;
  HmmModelFile f = ParseHmmModel(io::DumpJson(j), "m.json");
  EXPECT_FALSE(f.hmm.exit.has_value());
  EXPECT_TRUE(f.hmm.state_names.empty());
}

TEST(ParseHmmModelTest, RejectsTransitionRowNotSummingToOne) {
  io::Json j = CategoricalJson();
  j["transmat"][1] = {0.5, 0.25, 0.125};
  EXPECT_EQ(ParseError(j), "m.json:/transmat/1: row sums to 0.875, expected 1 (within 1e-09)");
  // With exits, the row and its exit sum to 1.
  io::Json e = GaussianJson();
  e["exit"][2] = 0.25;  // row 2: 0.5 + 0.25
  EXPECT_EQ(ParseError(e),
            "m.json:/transmat/2: row sums to 0.5 with exit 0.25, expected 1 (within 1e-09)");
  // Initial and emission probabilities are checked the same way.
  j = CategoricalJson();
  j["initial"] = {0.5, 0.25, 0.0};
  EXPECT_EQ(ParseError(j), "m.json:/initial: probabilities sum to 0.75, expected 1 (within 1e-09)");
  j = CategoricalJson();
  j["emission"]["probabilities"][2] = {0.0, 0.5, 0.0, 0.25};
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/probabilities/2: row sums to 0.75, expected 1 (within 1e-09)");
}

TEST(ParseHmmModelTest, RejectsProbabilitiesOutsideZeroToOne) {
  io::Json j = CategoricalJson();
  j["transmat"][2] = {-0.25, 0.25, 1.0};
  EXPECT_EQ(ParseError(j), "m.json:/transmat/2/0: probability -0.25, expected a value in [0, 1]");
  j = CategoricalJson();
  j["initial"] = {1.25, -0.25, 0.0};
  EXPECT_EQ(ParseError(j), "m.json:/initial/0: probability 1.25, expected a value in [0, 1]");
  j = CategoricalJson();
  j["emission"]["probabilities"][0][3] = -0.25;
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/probabilities/0/3: probability -0.25, expected a value in [0, 1]");
  io::Json e = GaussianJson();
  e["exit"][1] = -0.25;
  EXPECT_EQ(ParseError(e), "m.json:/exit/1: probability -0.25, expected a value in [0, 1]");
  e = GaussianJson();
  e["transmat"][1][1] = -0.5;
  EXPECT_EQ(ParseError(e), "m.json:/transmat/1/1: probability -0.5, expected a value in [0, 1]");
}

TEST(ParseHmmModelTest, RejectsNonPositiveVariance) {
  io::Json j = GaussianJson();
  j["emission"]["variances"][0][1] = 0.0;
  EXPECT_EQ(ParseError(j), "m.json:/emission/variances/0/1: expected a positive number, found 0");
  j = GaussianJson();
  j["emission"]["variances"][2][0] = -4.0;
  EXPECT_EQ(ParseError(j), "m.json:/emission/variances/2/0: expected a positive number, found -4");
}

TEST(ParseHmmModelTest, RejectsWrongShapes) {
  io::Json j = CategoricalJson();
  j["initial"] = {0.5, 0.5};
  EXPECT_EQ(ParseError(j), "m.json:/initial: expected an array of 3 elements, found 2");
  j = CategoricalJson();
  j["transmat"][2] = {0.5, 0.5};
  EXPECT_EQ(ParseError(j), "m.json:/transmat/2: expected an array of 3 elements, found 2");
  j = CategoricalJson();
  j["transmat"].erase(2);
  EXPECT_EQ(ParseError(j), "m.json:/transmat: expected an array of 3 elements, found 2");
  j = CategoricalJson();
  j["emission"]["symbols"] = 3;
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/probabilities/0: expected an array of 3 elements, found 4");
  io::Json e = GaussianJson();
  e["emission"]["means"][1] = {1.0};
  EXPECT_EQ(ParseError(e), "m.json:/emission/means/1: expected an array of 2 elements, found 1");
  e = GaussianJson();
  e["exit"] = {0.0, 0.0};
  EXPECT_EQ(ParseError(e), "m.json:/exit: expected an array of 3 elements, found 2");
  j = CategoricalJson();
  j["state_names"] = {"a", "b"};
  EXPECT_EQ(ParseError(j), "m.json:/state_names: expected an array of 3 elements, found 2");
  j = CategoricalJson();
  j["states"] = 0;
  EXPECT_EQ(ParseError(j), "m.json:/states: expected an integer in [1, 1048576], found 0");
  j = CategoricalJson();
  j["states"] = "3";
  EXPECT_EQ(ParseError(j), "m.json:/states: expected an integer, found the string \"3\"");
  j = CategoricalJson();
  j["transmat"] = "identity";
  EXPECT_EQ(ParseError(j), "m.json:/transmat: expected an array, found the string \"identity\"");
}

TEST(ParseHmmModelTest, RejectsMissingMembers) {
  io::Json j = CategoricalJson();
  j.erase("transmat");
  EXPECT_EQ(ParseError(j), "m.json:/: missing member \"transmat\"");
  j = CategoricalJson();
  j.erase("provenance");
  EXPECT_EQ(ParseError(j), "m.json:/: missing member \"provenance\"");
  j = CategoricalJson();
  j["provenance"].erase("cpu");
  EXPECT_EQ(ParseError(j), "m.json:/provenance: missing member \"cpu\"");
  j = CategoricalJson();
  j["emission"].erase("type");
  EXPECT_EQ(ParseError(j), "m.json:/emission: missing member \"type\"");
  io::Json e = GaussianJson();
  e["emission"].erase("variances");
  EXPECT_EQ(ParseError(e), "m.json:/emission: missing member \"variances\"");
}

TEST(ParseHmmModelTest, RejectsUnknownMembers) {
  io::Json j = CategoricalJson();
  j["transitions"] = j["transmat"];
  EXPECT_THAT(ParseError(j),
              StartsWith("m.json:/transitions: unknown member \"transitions\", expected one of "
                         "\"format\", \"version\", \"kind\", \"provenance\", \"states\""));
  j = CategoricalJson();
  j["emission"]["means"] = io::Json::array();
  EXPECT_EQ(
      ParseError(j),
      "m.json:/emission/means: unknown member \"means\", expected one of \"type\", \"symbols\", "
      "\"probabilities\"");
  j = CategoricalJson();
  j["provenance"]["host"] = "lab-3";
  EXPECT_THAT(ParseError(j), StartsWith("m.json:/provenance/host: unknown member \"host\""));
}

TEST(ParseHmmModelTest, RejectsUnknownEmissionType) {
  io::Json j = CategoricalJson();
  j["emission"]["type"] = "poisson";
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/type: emission type \"poisson\", expected \"categorical\", "
            "\"gaussian-diag\", \"gaussian-full\", \"gmm-diag\", \"gmm-full\", "
            "\"product-categorical\", \"classifier-posterior\" or \"scaled-posterior\"");
}

TEST(ParseHmmModelTest, RejectsAnotherKind) {
  io::Json j = CategoricalJson();
  j["kind"] = "markov-chain";
  EXPECT_EQ(ParseError(j), "m.json:/kind: model kind \"markov-chain\", expected \"hmm\"");
}

TEST(ParseHmmModelTest, RejectsNewerVersionsAskingToUpgrade) {
  io::Json j = CategoricalJson();
  j["version"] = kHmmModelVersion + 1;
  const std::string message = ParseError(j);
  EXPECT_THAT(message, StartsWith("m.json:/version: "));
  EXPECT_THAT(message,
              HasSubstr("model version 2 is newer than this build of apprentice reads (up to 1)"));
  EXPECT_THAT(message, HasSubstr("upgrade apprentice"));
  j["version"] = 0;
  EXPECT_EQ(ParseError(j), "m.json:/version: expected an integer ≥ 1, found 0");
  j["version"] = "1";
  EXPECT_EQ(ParseError(j), "m.json:/version: expected an integer, found the string \"1\"");
}

TEST(ParseHmmModelTest, RejectsAnotherFormat) {
  io::Json j = CategoricalJson();
  j["format"] = "apprentice-modle";
  EXPECT_EQ(ParseError(j),
            "m.json:/format: format \"apprentice-modle\", expected \"apprentice-model\"");
  EXPECT_EQ(ParseTextError("[1, 2]"),
            "m.json:/: expected a JSON object (an apprentice model file)");
}

TEST(ParseHmmModelTest, SyntaxErrorsNameLineAndColumn) {
  // Line 3 is `  "version": 1,,`: two spaces, `"version":` in columns 3-12, a
  // space, `1` at 14, `,` at 15 and the unexpected `,` at column 16.
  const std::string text =
      "{\n"
      "  \"format\": \"apprentice-model\",\n"
      "  \"version\": 1,,\n"
      "  \"kind\": \"hmm\"\n"
      "}\n";
  const std::string message = ParseTextError(text);
  EXPECT_THAT(message, StartsWith("m.json:3:16: invalid JSON: syntax error"));
  // Columns count characters, not bytes: in `  "cafe": ]` the `]` is the 11th
  // character (but the 12th byte, "e" being two).
  EXPECT_THAT(ParseTextError("{\n  \"café\": ]\n}\n"),
              StartsWith("m.json:2:11: invalid JSON: syntax error"));
  // An error on the first line: `{"format": }` has the `}` at column 12.
  EXPECT_THAT(ParseTextError("{\"format\": }"),
              StartsWith("m.json:1:12: invalid JSON: syntax error"));
}

TEST(ParseHmmModelTest, RejectsDuplicateKeys) {
  const std::string good = io::DumpJson(CategoricalJson());
  // A second "kind" at the top level.
  std::string text = good;
  const std::string kind = "\"kind\": \"hmm\",";
  ASSERT_NE(text.find(kind), std::string::npos);
  text.replace(text.find(kind), kind.size(), kind + " \"kind\": \"hmm\",");
  EXPECT_EQ(ParseTextError(text),
            "m.json:/: member \"kind\" appears twice, expected unique member names");
  // A second "cpu" inside the provenance.
  text = good;
  const std::string cpu = "\"cpu\": \"Test CPU @ 3.00GHz\",";
  ASSERT_NE(text.find(cpu), std::string::npos);
  text.replace(text.find(cpu), cpu.size(), cpu + " \"cpu\": \"other\",");
  EXPECT_EQ(ParseTextError(text),
            "m.json:/provenance: member \"cpu\" appears twice, expected unique member names");
  // Inside the emission, after the arrays.
  text = good;
  const std::string type = "\"type\": \"categorical\",";
  ASSERT_NE(text.find(type), std::string::npos);
  text.replace(text.find(type), type.size(), type + " \"type\": \"categorical\",");
  EXPECT_EQ(ParseTextError(text),
            "m.json:/emission: member \"type\" appears twice, expected unique member names");
}

TEST(ParseHmmModelTest, RejectsBadProvenance) {
  io::Json j = CategoricalJson();
  j["provenance"]["seed"] = -1;
  EXPECT_EQ(ParseError(j), "m.json:/provenance/seed: expected a non-negative integer seed or null");
  j["provenance"]["seed"] = 1.5;
  EXPECT_EQ(ParseError(j), "m.json:/provenance/seed: expected a non-negative integer seed or null");
  j = CategoricalJson();
  j["provenance"]["threads"] = 0;
  EXPECT_EQ(ParseError(j),
            "m.json:/provenance/threads: expected an integer in [1, 1048576], found 0");
  j = CategoricalJson();
  j["provenance"] = "unknown";
  EXPECT_EQ(ParseError(j), "m.json:/provenance: expected an object, found the string \"unknown\"");
}

TEST(ParseHmmModelTest, RejectsBadStateNames) {
  io::Json j = CategoricalJson();
  j["state_names"] = {"a", "b", "a"};
  EXPECT_EQ(ParseError(j),
            "m.json:/state_names/2: state name \"a\" appears twice, expected unique names");
  j["state_names"] = {"a", "", "c"};
  EXPECT_EQ(ParseError(j), "m.json:/state_names/1: expected a non-empty string, found \"\"");
}

// ---------------------------------------------------------------------------
// golden v1 files: every later version of apprentice must still read these
// unchanged. They are hand-written (tests/data/golden/); never regenerate them
// with a newer writer. Literals below are the files' decimal texts, which
// parse to the same doubles as the C++ literals.

std::string GoldenPath(const std::string& name) {
  return apprentice::testing::TestDataDir() + "/golden/" + name;
}

TEST(HmmGoldenV1Test, Categorical) {
  HmmModelFile f = ReadHmmModel(GoldenPath("hmm_v1_categorical.json"));
  EXPECT_EQ(f.header.kind, "hmm");
  EXPECT_EQ(f.header.version, 1);
  const Provenance& p = f.header.provenance;
  EXPECT_EQ(p.apprentice_version, "0.1.0");
  EXPECT_EQ(p.git_commit, "34658e5a0b1c");
  EXPECT_EQ(p.command_line, "apprentice train hmm --states 3 --emission categorical recordings/");
  EXPECT_EQ(p.seed, std::nullopt);
  EXPECT_EQ(p.threads, 1);
  EXPECT_EQ(p.cpu, "Intel(R) Xeon(R) CPU E5-2690 v4 @ 2.60GHz");
  EXPECT_EQ(p.build_flags, "GNU 12.2.0 Release -O3 -DNDEBUG -march=native");

  const HmmParameters& h = f.hmm;
  ASSERT_EQ(h.num_states(), 3);
  EXPECT_EQ(h.initial, Vec({0.5, 0.25, 0.25}));
  EXPECT_EQ(h.transitions, Mat({{0.8, 0.15, 0.05}, {0.1, 0.7, 0.2}, {0.0, 0.25, 0.75}}));
  EXPECT_FALSE(h.exit.has_value());
  const auto* c = std::get_if<CategoricalEmissionParameters>(&h.emission);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->probabilities,
            Mat({{0.7, 0.1, 0.1, 0.1}, {0.25, 0.25, 0.25, 0.25}, {0.0, 0.0, 0.5, 0.5}}));
  EXPECT_EQ(h.state_names, (std::vector<std::string>{"reach", "grasp", "lift"}));
  Validate(h);
}

TEST(HmmGoldenV1Test, GaussianDiag) {
  HmmModelFile f = ReadHmmModel(GoldenPath("hmm_v1_gaussian_diag.json"));
  EXPECT_EQ(f.header.kind, "hmm");
  EXPECT_EQ(f.header.version, 1);
  const Provenance& p = f.header.provenance;
  EXPECT_EQ(p.apprentice_version, "0.1.0");
  EXPECT_EQ(p.git_commit, "34658e5a0b1c");
  EXPECT_EQ(p.command_line,
            "apprentice train hmm --states 3 --emission gaussian-diag --seed 42 recordings/");
  EXPECT_EQ(p.seed, 42u);
  EXPECT_EQ(p.threads, 8);
  EXPECT_EQ(p.cpu, "AMD EPYC 7763 64-Core Processor");
  EXPECT_EQ(p.build_flags, "Clang 16.0.6 RelWithDebInfo -O2 -g -DNDEBUG -march=native");

  const HmmParameters& h = f.hmm;
  ASSERT_EQ(h.num_states(), 3);
  EXPECT_EQ(h.initial, Vec({1.0, 0.0, 0.0}));
  EXPECT_EQ(h.transitions, Mat({{0.9, 0.1, 0.0}, {0.0, 0.85, 0.1}, {0.0, 0.0, 0.5}}));
  ASSERT_TRUE(h.exit.has_value());
  EXPECT_EQ(*h.exit, Vec({0.0, 0.05, 0.5}));
  const auto* g = std::get_if<GaussianDiagEmissionParameters>(&h.emission);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->means, Mat({{0.0, -1.5}, {12.25, 3.0}, {-7.125, 0.001}}));
  EXPECT_EQ(g->variances, Mat({{1.0, 0.5}, {2.25, 0.01}, {4.0, 1e-06}}));
  EXPECT_TRUE(h.state_names.empty());
  Validate(h);
}

// ---------------------------------------------------------------------------
// The emission kinds added in version 1 after the first release (backward
// compatible: the existing kinds and files read exactly as before).

TEST(HmmNewKindsTest, RoundTripIsExactAndBytesAreStable) {
  for (const HmmParameters& h : NewKinds()) {
    HmmModelFile f = RoundTrip(h, TestProvenance());
    ExpectBitIdentical(h, f.hmm);
    const std::string first = io::DumpJson(HmmModelToJson(h, TestProvenance()));
    EXPECT_EQ(io::DumpJson(HmmModelToJson(f.hmm, f.header.provenance)), first);
  }
}

TEST(HmmNewKindsTest, WritesTheDocumentedEmissionMembers) {
  auto keys = [](const HmmParameters& h) {
    io::Json e = HmmModelToJson(h, TestProvenance())["emission"];
    std::vector<std::string> out;
    for (auto it = e.begin(); it != e.end(); ++it) out.push_back(it.key());
    return out;
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(keys(GoodGaussianFull()), (V{"type", "dimensions", "means", "covariances"}));
  EXPECT_EQ(keys(GoodGmmDiag()),
            (V{"type", "components", "dimensions", "weights", "means", "variances"}));
  EXPECT_EQ(keys(GoodGmmFull()),
            (V{"type", "components", "dimensions", "weights", "means", "covariances"}));
  EXPECT_EQ(keys(GoodProductCategorical()), (V{"type", "channels", "symbols", "probabilities"}));
  EXPECT_EQ(keys(GoodClassifierPosterior()), (V{"type", "classes", "trainable", "confusion"}));
  EXPECT_EQ(keys(GoodScaledPosterior()),
            (V{"type", "classes", "state_classes", "priors", "weight", "floor"}));
  io::Json sp = HmmModelToJson(GoodScaledPosterior(), TestProvenance());
  EXPECT_EQ(sp["emission"]["classes"], 3);
  EXPECT_EQ(sp["emission"]["state_classes"], io::Json::parse("[2, 0]"));
  EXPECT_EQ(sp["emission"]["priors"], io::Json::parse("[0.5, 0.25, 0.25]"));
  EXPECT_EQ(sp["emission"]["weight"], 0.75);
  EXPECT_EQ(sp["emission"]["floor"], 0.0625);
  io::Json j = HmmModelToJson(GoodProductCategorical(), TestProvenance());
  EXPECT_EQ(j["emission"]["symbols"], io::Json::parse("[2, 3]"));
  EXPECT_EQ(j["emission"]["probabilities"][1][1][2], 0.5);
  io::Json g = HmmModelToJson(GoodGmmFull(), TestProvenance());
  EXPECT_EQ(g["emission"]["covariances"][1][1][0][1], -1.0);
  EXPECT_EQ(g["emission"]["means"][1][1][1], -3.0);
}

io::Json Json(const HmmParameters& h) { return HmmModelToJson(h, TestProvenance()); }

TEST(ParseHmmModelTest, RejectsMalformedGaussianFull) {
  io::Json j = Json(GoodGaussianFull());
  j["emission"]["covariances"][1] = io::Json::parse("[[1.0, 2.0], [2.0, 1.0]]");
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/covariances/1: covariance is not positive definite (its Cholesky "
            "factorisation fails), expected a symmetric positive-definite matrix");
  j = Json(GoodGaussianFull());
  j["emission"]["covariances"][0][1][0] = 0.25;
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/covariances/0/1/0: covariance entry 0.25 differs from its transpose "
            "entry (0, 1) = 0.5, expected a symmetric matrix");
  j = Json(GoodGaussianFull());
  j["emission"]["covariances"][0][1] = {0.5};
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/covariances/0/1: expected an array of 2 elements, found 1");
  j = Json(GoodGaussianFull());
  j["emission"]["covariances"].erase(1);
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/covariances: expected an array of 2 elements, found 1");
  j = Json(GoodGaussianFull());
  j["emission"]["variances"] = j["emission"]["means"];
  EXPECT_THAT(ParseError(j),
              StartsWith("m.json:/emission/variances: unknown member \"variances\""));
  j = Json(GoodGaussianFull());
  j["emission"].erase("covariances");
  EXPECT_EQ(ParseError(j), "m.json:/emission: missing member \"covariances\"");
  j = Json(GoodGaussianFull());
  j["emission"]["means"][0][0] = "0";
  EXPECT_EQ(ParseError(j), "m.json:/emission/means/0/0: expected a number, found the string \"0\"");
}

TEST(ParseHmmModelTest, RejectsMalformedGaussianMixtures) {
  io::Json j = Json(GoodGmmDiag());
  j["emission"]["weights"][1] = {0.5, 0.25};
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/weights/1: row sums to 0.75, expected 1 (within 1e-09)");
  j = Json(GoodGmmDiag());
  j["emission"]["variances"][0][1][0] = 0.0;
  EXPECT_EQ(ParseError(j), "m.json:/emission/variances/0/1/0: expected a positive number, found 0");
  j = Json(GoodGmmDiag());
  j["emission"]["means"][1] = io::Json::parse("[[2.0, 2.0]]");
  EXPECT_EQ(ParseError(j), "m.json:/emission/means/1: expected an array of 2 elements, found 1");
  j = Json(GoodGmmDiag());
  j["emission"]["components"] = 0;
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/components: expected an integer in [1, 65536], found 0");
  j = Json(GoodGmmDiag());
  j["emission"]["covariances"] = io::Json::array();
  EXPECT_THAT(ParseError(j),
              StartsWith("m.json:/emission/covariances: unknown member \"covariances\""));

  j = Json(GoodGmmFull());
  j["emission"]["covariances"][1] = io::Json::array({j["emission"]["covariances"][1][0]});
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/covariances/1: expected an array of 2 elements, found 1");
  j = Json(GoodGmmFull());
  j["emission"]["covariances"][1][0] = io::Json::parse("[[1.0, 0.0], [0.0, 0.0]]");
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/covariances/1/0: covariance is not positive definite (its Cholesky "
            "factorisation fails), expected a symmetric positive-definite matrix");
  j = Json(GoodGmmFull());
  j["emission"]["weights"][0][0] = -0.25;
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/weights/0/0: probability -0.25, expected a value in [0, 1]");
  j = Json(GoodGmmFull());
  j["emission"]["dimensions"] = 3;
  EXPECT_EQ(ParseError(j), "m.json:/emission/means/0/0: expected an array of 3 elements, found 2");
}

TEST(ParseHmmModelTest, RejectsMalformedDiscreteKinds) {
  io::Json j = Json(GoodProductCategorical());
  j["emission"]["symbols"] = {2};
  EXPECT_EQ(ParseError(j), "m.json:/emission/symbols: expected an array of 2 elements, found 1");
  j = Json(GoodProductCategorical());
  j["emission"]["probabilities"][1][0] = {0.5, 0.0, 0.0};
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/probabilities/1/0: row sums to 0.5, expected 1 (within 1e-09)");
  j = Json(GoodProductCategorical());
  j["emission"]["symbols"][1] = 2;
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/probabilities/1/0: expected an array of 2 elements, found 3");
  j = Json(GoodProductCategorical());
  j["emission"]["channels"] = 0;
  EXPECT_EQ(ParseError(j), "m.json:/emission/channels: expected an integer in [1, 65536], found 0");
  j = Json(GoodProductCategorical());
  j["emission"]["symbols"][0] = 0;
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/symbols/0: expected an integer in [1, 16777216], found 0");

  j = Json(GoodClassifierPosterior());
  j["emission"]["trainable"] = "yes";
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/trainable: expected true or false, found the string \"yes\"");
  j = Json(GoodClassifierPosterior());
  j["emission"].erase("trainable");
  EXPECT_EQ(ParseError(j), "m.json:/emission: missing member \"trainable\"");
  j = Json(GoodClassifierPosterior());
  j["emission"]["confusion"][1] = {0.125, 0.75};
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/confusion/1: row sums to 0.875, expected 1 (within 1e-09)");
  j = Json(GoodClassifierPosterior());
  j["emission"]["classes"] = 3;
  EXPECT_EQ(ParseError(j),
            "m.json:/emission/confusion/0: expected an array of 3 elements, found 2");
}

TEST(ParseHmmModelTest, RejectsMalformedScaledPosterior) {
  const auto error = [](auto edit) {
    io::Json j = Json(GoodScaledPosterior());
    edit(j["emission"]);
    return ParseError(j);
  };
  using J = io::Json;
  EXPECT_EQ(error([](J& e) { e["state_classes"][1] = 3; }),
            "m.json:/emission/state_classes/1: expected an integer in [0, 2], found 3");
  EXPECT_EQ(error([](J& e) { e["state_classes"][0] = -1; }),
            "m.json:/emission/state_classes/0: expected an integer in [0, 2], found -1");
  EXPECT_EQ(error([](J& e) { e["state_classes"][0] = 0.5; }),
            "m.json:/emission/state_classes/0: expected an integer, found the number 0.5");
  EXPECT_EQ(error([](J& e) { e["state_classes"] = {0}; }),
            "m.json:/emission/state_classes: expected an array of 2 elements, found 1");
  EXPECT_EQ(error([](J& e) {
              e["priors"] = {0.75, 0.5, -0.25};
            }),
            "m.json:/emission/priors/2: probability -0.25, expected a value in [0, 1]");
  EXPECT_EQ(error([](J& e) {
              e["priors"] = {0.75, 0.0, 0.25};
            }),
            "m.json:/emission/priors/1: probability 0, expected a value in (0, 1]");
  EXPECT_EQ(error([](J& e) { e["priors"][2] = 0.125; }),
            "m.json:/emission/priors: probabilities sum to 0.875, expected 1 (within 1e-09)");
  EXPECT_EQ(error([](J& e) {
              e["priors"] = {0.5, 0.5};
            }),
            "m.json:/emission/priors: expected an array of 3 elements, found 2");
  EXPECT_EQ(error([](J& e) { e["weight"] = 0; }),
            "m.json:/emission/weight: expected a number in (0, 1e9], found 0");
  EXPECT_EQ(error([](J& e) { e["weight"] = -1.5; }),
            "m.json:/emission/weight: expected a number in (0, 1e9], found -1.5");
  EXPECT_EQ(error([](J& e) { e["weight"] = 1e308; }),
            "m.json:/emission/weight: expected a number in (0, 1e9], found 1e+308");
  EXPECT_EQ(error([](J& e) { e["weight"] = "1"; }),
            "m.json:/emission/weight: expected a number, found the string \"1\"");
  EXPECT_EQ(error([](J& e) { e["floor"] = 1; }),
            "m.json:/emission/floor: expected a number in [0, 1), found 1");
  EXPECT_EQ(error([](J& e) { e["floor"] = -0.25; }),
            "m.json:/emission/floor: expected a number in [0, 1), found -0.25");
  EXPECT_EQ(error([](J& e) { e["classes"] = 0; }),
            "m.json:/emission/classes: expected an integer in [1, 16777216], found 0");
  EXPECT_EQ(error([](J& e) { e["classes"] = 2; }),
            "m.json:/emission/state_classes/0: expected an integer in [0, 1], found 2");
  for (const char* member : {"classes", "state_classes", "priors", "weight", "floor"}) {
    EXPECT_EQ(error([&](J& e) { e.erase(member); }),
              fmt::format("m.json:/emission: missing member \"{}\"", member));
  }
  EXPECT_THAT(error([](J& e) { e["confusion"] = J::array(); }),
              StartsWith("m.json:/emission/confusion: unknown member \"confusion\""));
  // A floor of 0 (no floor) and a large weight are valid.
  io::Json j = Json(GoodScaledPosterior());
  j["emission"]["floor"] = 0;
  j["emission"]["weight"] = 1e6;
  const HmmModelFile f = ParseHmmModel(io::DumpJson(j), "m.json");
  const auto& e = std::get<ScaledPosteriorEmissionParameters>(f.hmm.emission);
  EXPECT_EQ(e.floor, 0.0);
  EXPECT_EQ(e.weight, 1e6);
}

TEST(HmmGoldenV1Test, GaussianFull) {
  HmmModelFile f = ReadHmmModel(GoldenPath("hmm_v1_gaussian_full.json"));
  EXPECT_EQ(f.header.version, 1);
  EXPECT_EQ(f.header.provenance.seed, 7u);
  EXPECT_EQ(f.header.provenance.threads, 4);
  const HmmParameters& h = f.hmm;
  ASSERT_EQ(h.num_states(), 2);
  EXPECT_EQ(h.initial, Vec({0.75, 0.25}));
  EXPECT_EQ(h.transitions, Mat({{0.9, 0.1}, {0.2, 0.8}}));
  const auto* g = std::get_if<GaussianFullEmissionParameters>(&h.emission);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->means, Mat({{0.5, -1.25, 3.0}, {-2.0, 0.0, 1e-05}}));
  ASSERT_EQ(g->covariances.size(), 2u);
  EXPECT_EQ(g->covariances[0], Mat({{2.0, 0.5, -0.25}, {0.5, 1.0, 0.125}, {-0.25, 0.125, 0.75}}));
  EXPECT_EQ(g->covariances[1], Mat({{0.01, 0.0, 0.0}, {0.0, 4.0, -1.5}, {0.0, -1.5, 1.0}}));
  EXPECT_EQ(h.state_names, (std::vector<std::string>{"open", "closed"}));
  EXPECT_EQ(std::get<Hmm<GaussianFullEmission>>(MakeHmm(h)).emission().num_dimensions(), 3);
}

TEST(HmmGoldenV1Test, GmmDiag) {
  HmmModelFile f = ReadHmmModel(GoldenPath("hmm_v1_gmm_diag.json"));
  EXPECT_EQ(f.header.provenance.seed, std::nullopt);
  const HmmParameters& h = f.hmm;
  ASSERT_TRUE(h.exit.has_value());
  EXPECT_EQ(*h.exit, Vec({0.0, 0.5}));
  const auto* g = std::get_if<GaussianMixtureDiagEmissionParameters>(&h.emission);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->weights, Mat({{0.3, 0.7}, {1.0, 0.0}}));
  ASSERT_EQ(g->means.size(), 2u);
  EXPECT_EQ(g->means[0], Mat({{0.0, 1.0}, {-3.5, 2.25}}));
  EXPECT_EQ(g->means[1], Mat({{10.0, -10.0}, {0.125, 0.0}}));
  EXPECT_EQ(g->variances[0], Mat({{1.0, 0.5}, {2.0, 0.25}}));
  EXPECT_EQ(g->variances[1], Mat({{1e-06, 3.0}, {1.0, 1.0}}));
  EXPECT_EQ(std::get<Hmm<GaussianMixtureDiagEmission>>(MakeHmm(h)).emission().num_components(), 2);
}

TEST(HmmGoldenV1Test, GmmFull) {
  HmmModelFile f = ReadHmmModel(GoldenPath("hmm_v1_gmm_full.json"));
  EXPECT_EQ(f.header.provenance.seed, 3u);
  const HmmParameters& h = f.hmm;
  const auto* g = std::get_if<GaussianMixtureFullEmissionParameters>(&h.emission);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->weights, Mat({{0.25, 0.75}, {0.6, 0.4}}));
  EXPECT_EQ(g->means[1], Mat({{-2.0, 4.0}, {3.0, 3.0}}));
  ASSERT_EQ(g->covariances.size(), 2u);
  ASSERT_EQ(g->covariances[1].size(), 2u);
  EXPECT_EQ(g->covariances[0][0], Mat({{1.0, 0.8}, {0.8, 1.0}}));
  EXPECT_EQ(g->covariances[1][1], Mat({{0.04, 0.01}, {0.01, 0.09}}));
  EXPECT_EQ(std::get<Hmm<GaussianMixtureFullEmission>>(MakeHmm(h)).emission().num_dimensions(), 2);
}

TEST(HmmGoldenV1Test, ProductCategorical) {
  HmmModelFile f = ReadHmmModel(GoldenPath("hmm_v1_product_categorical.json"));
  const HmmParameters& h = f.hmm;
  const auto* p = std::get_if<ProductCategoricalEmissionParameters>(&h.emission);
  ASSERT_NE(p, nullptr);
  ASSERT_EQ(p->probabilities.size(), 2u);
  EXPECT_EQ(p->probabilities[0], Mat({{0.7, 0.2, 0.1}, {0.1, 0.8, 0.1}, {0.0, 0.5, 0.5}}));
  EXPECT_EQ(p->probabilities[1], Mat({{0.9, 0.1}, {0.5, 0.5}, {0.05, 0.95}}));
  EXPECT_EQ(h.state_names, (std::vector<std::string>{"reach", "grasp", "lift"}));
  EXPECT_EQ(std::get<Hmm<ProductCategoricalEmission>>(MakeHmm(h)).emission().num_channels(), 2);
}

TEST(HmmGoldenV1Test, ClassifierPosterior) {
  HmmModelFile f = ReadHmmModel(GoldenPath("hmm_v1_classifier_posterior.json"));
  const HmmParameters& h = f.hmm;
  const auto* c = std::get_if<ClassifierPosteriorEmissionParameters>(&h.emission);
  ASSERT_NE(c, nullptr);
  EXPECT_FALSE(c->trainable);
  EXPECT_EQ(c->confusion, Mat({{0.8329, 0.0444, 0.034, 0.0887},
                               {0.0156, 0.9, 0.0496, 0.0348},
                               {0.0, 0.0, 0.9506, 0.0494}}));
  EXPECT_EQ(h.transitions(0, 2), 0.0);
  EXPECT_FALSE(std::get<Hmm<ClassifierPosteriorEmission>>(MakeHmm(h)).emission().trainable());
}

TEST(HmmGoldenV1Test, ScaledPosterior) {
  HmmModelFile f = ReadHmmModel(GoldenPath("hmm_v1_scaled_posterior.json"));
  EXPECT_EQ(f.header.version, 1);
  EXPECT_EQ(f.header.provenance.seed, std::nullopt);
  const HmmParameters& h = f.hmm;
  ASSERT_EQ(h.num_states(), 4);
  EXPECT_FALSE(h.exit.has_value());
  EXPECT_EQ(h.initial, Vec({1.0, 0.0, 0.0, 0.0}));
  EXPECT_EQ(h.transitions(3, 3), 1.0);
  const auto* s = std::get_if<ScaledPosteriorEmissionParameters>(&h.emission);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->state_classes, (std::vector<int>{0, 1, 1, 2}));
  EXPECT_EQ(s->priors, Vec({0.3, 0.45, 0.25}));
  EXPECT_EQ(s->weight, 0.5);
  EXPECT_EQ(s->floor, 0.0001);
  EXPECT_EQ(h.state_names, (std::vector<std::string>{"reach", "grasp-1", "grasp-2", "lift"}));
  const auto engine = std::get<Hmm<ScaledPosteriorEmission>>(MakeHmm(h));
  EXPECT_EQ(engine.emission().num_classes(), 3);
  EXPECT_EQ(engine.emission().weight(), 0.5);
  const FrameWidth width = FrameWidthOf(EngineHmm(f, "g.json"));
  EXPECT_EQ(width.count, 3);
  EXPECT_EQ(width.unit, "classes");
}

TEST(HmmModelFileTest, DescriptionNamesTheFrameWidth) {
  const HmmModelFile f = RoundTrip(GoodGaussianWithExit(), TestProvenance());
  const auto j = HmmModelDescription("m.json", f, models::FrameWidthOf(EngineHmm(f, "m.json")));
  EXPECT_EQ(j["file"], "m.json");
  EXPECT_EQ(j["kind"], "hmm");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["states"], 3);
  EXPECT_EQ(j["emission"], "gaussian-diag");
  EXPECT_EQ(j["dimensions"], 2);
  EXPECT_EQ(j["exit_probabilities"], true);
  EXPECT_EQ(j["provenance"], ProvenanceToJson(TestProvenance()));
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"file", "kind", "version", "states", "emission",
                                            "dimensions", "exit_probabilities", "provenance"}));
}

}  // namespace
}  // namespace apprentice::io
