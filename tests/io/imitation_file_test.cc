// SPDX-License-Identifier: Apache-2.0
// The "imitation" model file (src/io/imitation_file.cc): the hand-written
// golden v1 file, exact and byte-stable round trips (of the golden and of a
// fitted model), the documented member order, writing validates first, and
// malformed files located at their JSON Pointer.
#include "apprentice/io/imitation_file.h"

#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"
#include "imitation/synthetic.h"
#include "models/hmm_parameters_fixtures.h"
#include "test_paths.h"
#include "test_util.h"

namespace apprentice::io {
namespace {

using apprentice::testing::InvalidArgumentMessage;
using apprentice::testing::MessageOf;
using models::fixtures::TestProvenance;
using ::testing::HasSubstr;

std::string GoldenPath() {
  return apprentice::testing::TestDataDir() + "/golden/imitation_v1.json";
}

ImitationModelFile Golden() { return ReadImitationModel(GoldenPath()); }

TEST(ImitationGoldenV1Test, ReadsEveryMember) {
  const ImitationModelFile f = Golden();
  EXPECT_EQ(f.header.kind, "imitation");
  EXPECT_EQ(f.header.version, 1);
  EXPECT_EQ(f.header.provenance.git_commit, "c7626b6a1f2e");
  EXPECT_EQ(f.header.provenance.seed, 0u);
  const imitation::ImitationModel& m = f.model;
  EXPECT_EQ(m.label_key, "class");
  EXPECT_EQ(m.frames, 3);
  EXPECT_TRUE(m.shift_start);
  EXPECT_EQ(m.rule, imitation::RejectionRule::kMargin);
  EXPECT_EQ(m.reject_quantile, 0.1);
  ASSERT_EQ(m.modalities.size(), 2u);
  EXPECT_EQ(m.modalities[1].name, "joints");
  EXPECT_EQ(m.modalities[1].pattern, "joint_*");
  EXPECT_EQ(m.modalities[1].channels, (std::vector<std::string>{"joint_1", "joint_2"}));
  EXPECT_EQ(m.modalities[1].sigma_min, 1.5);
  EXPECT_EQ(m.modalities[1].sigma_max, 40.0);
  ASSERT_EQ(m.gestures.size(), 2u);
  const imitation::GestureModel& wave = m.gestures[1];
  EXPECT_EQ(wave.name, "wave");
  EXPECT_EQ(wave.demonstrations, 3);
  EXPECT_EQ(wave.pca[0].num_components(), 2);
  EXPECT_EQ(wave.pca[1].components(0, 1), 1.0);
  EXPECT_EQ(wave.hmm.num_states(), 1);
  EXPECT_EQ(imitation::DimensionOffset(wave, 1), 2);
  EXPECT_EQ(wave.mean_scores(1, 2), 9.5);
  ASSERT_EQ(wave.thresholds.size(), 3u);
  EXPECT_EQ(wave.thresholds[1].subset, 2u);
  EXPECT_EQ(wave.thresholds[1].log_likelihood, -3.5);
  EXPECT_EQ(wave.thresholds[1].margin, 0.125);
  EXPECT_NO_THROW(imitation::Validate(m));
}

TEST(ImitationModelFileTest, RoundTripIsExactAndBytesAreStable) {
  const ImitationModelFile f = Golden();
  const std::string first = DumpJson(ImitationModelToJson(f.model, f.header.provenance));
  const ImitationModelFile again = ParseImitationModel(first, "m.json");
  EXPECT_EQ(DumpJson(ImitationModelToJson(again.model, again.header.provenance)), first);
  EXPECT_EQ(again.header.provenance, f.header.provenance);
  const std::string path = ::testing::TempDir() + "/apprentice_imitation_round.json";
  WriteImitationModel(path, again.model, f.header.provenance);
  EXPECT_EQ(ReadInputFile(path), first);
  std::filesystem::remove(path);
}

TEST(ImitationModelFileTest, AFittedModelRoundTripsBitForBit) {
  const Dataset d = apprentice::testing::SyntheticDataset({"circle", "line"}, 1, 2);
  const auto fit = imitation::Fit(d, imitation::ParseModalities("hand=hand_*,joints=joint_*"),
                                  {.frames = 20, .max_states = 3});
  const std::string text = DumpJson(ImitationModelToJson(fit.model, TestProvenance()));
  const ImitationModelFile back = ParseImitationModel(text, "m.json");
  EXPECT_EQ(DumpJson(ImitationModelToJson(back.model, TestProvenance())), text);
  for (size_t g = 0; g < 2; ++g) {
    EXPECT_EQ(back.model.gestures[g].mean_scores, fit.model.gestures[g].mean_scores);
    EXPECT_EQ(back.model.gestures[g].start, fit.model.gestures[g].start);
    EXPECT_EQ(back.model.gestures[g].time_variances, fit.model.gestures[g].time_variances);
    EXPECT_EQ(back.model.gestures[g].thresholds[2].log_likelihood,
              fit.model.gestures[g].thresholds[2].log_likelihood);
  }
  // The read model recognises exactly as the fitted one.
  const imitation::Recognition a = imitation::Recognize(fit.model, d[1], 1);
  const imitation::Recognition b = imitation::Recognize(back.model, d[1], 1);
  EXPECT_EQ(a.log_likelihoods, b.log_likelihoods);
  EXPECT_EQ(a.score, b.score);
}

TEST(ImitationModelFileTest, WritesTheDocumentedMembersInOrder) {
  const Json j = ImitationModelToJson(Golden().model, TestProvenance());
  const auto keys = [](const Json& o) {
    std::vector<std::string> out;
    for (auto it = o.begin(); it != o.end(); ++it) out.push_back(it.key());
    return out;
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(keys(j),
            (V{"format", "version", "kind", "provenance", "label_key", "frames", "shift_start",
               "rejection_rule", "reject_quantile", "modalities", "gestures"}));
  EXPECT_EQ(keys(j["modalities"][0]),
            (V{"name", "pattern", "stream", "num_channels", "channels", "sigma_min", "sigma_max"}));
  EXPECT_EQ(keys(j["gestures"][0]), (V{"name", "demonstrations", "pca", "hmm", "mean_scores",
                                       "start", "time_means", "time_variances", "thresholds"}));
}

TEST(ImitationModelFileTest, WritingValidatesFirst) {
  imitation::ImitationModel m = Golden().model;
  m.gestures[0].thresholds.pop_back();
  EXPECT_THAT(InvalidArgumentMessage([&] { ImitationModelToJson(m, TestProvenance()); }),
              HasSubstr("gesture line: expected 3 thresholds"));
  const std::string path = ::testing::TempDir() + "/apprentice_imitation_invalid.json";
  std::filesystem::remove(path);
  EXPECT_THROW(WriteImitationModel(path, m, TestProvenance()), InvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(path));
}

// ---------------------------------------------------------------------------
// Malformed files: each case edits the golden file's JSON.

Json GoldenJson() { return ParseJson(ReadInputFile(GoldenPath()), "g.json").root().raw(); }

std::string ParseError(const Json& j) {
  return MessageOf<InputError>([&] { ParseImitationModel(DumpJson(j), "m.json"); });
}

TEST(ParseImitationModelTest, RejectsAnotherKindAndUnknownMembers) {
  Json j = GoldenJson();
  j["kind"] = "hmm";
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/kind"));
  j = GoldenJson();
  j["modalites"] = Json::array();
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/modalites"));
  j = GoldenJson();
  j["gestures"][0]["extra"] = 1;
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/gestures/0"));
  j = GoldenJson();
  j.erase("frames");
  EXPECT_THAT(ParseError(j), HasSubstr("frames"));
}

TEST(ParseImitationModelTest, RejectsBadValuesAtTheirPointer) {
  Json j = GoldenJson();
  j["rejection_rule"] = "vote";
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/rejection_rule"));
  j = GoldenJson();
  j["reject_quantile"] = 1.0;
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/reject_quantile"));
  j = GoldenJson();
  j["modalities"][0]["sigma_min"] = -1;
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/modalities/0/sigma_min"));
  j = GoldenJson();
  j["modalities"][0]["channels"] = {"hand_x"};
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/modalities/0/channels"));
  j = GoldenJson();
  j["gestures"][0]["hmm"]["transmat"][0] = {0.5, 0.25};
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/gestures/0/hmm/transmat/0"));
  j = GoldenJson();
  j["gestures"][1]["mean_scores"][0] = {0.0, 1.0};
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/gestures/1/mean_scores/0"));
  j = GoldenJson();
  j["gestures"][0]["thresholds"][0]["margin"] = -0.5;
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/gestures/0/thresholds/0/margin"));
  j = GoldenJson();
  j["gestures"][0]["pca"][0]["components"] = {{0.6, 0.6}};
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/gestures/0/pca/0"));
}

TEST(ParseImitationModelTest, RejectsCrossMemberProblems) {
  Json j = GoldenJson();
  j["gestures"][0]["hmm"]["emission"] = {
      {"type", "categorical"}, {"symbols", 2}, {"probabilities", {{0.5, 0.5}, {0.5, 0.5}}}};
  EXPECT_THAT(ParseError(j),
              HasSubstr("m.json:/gestures/0/hmm: expected a gaussian-diag emission, found "
                        "categorical"));
  j = GoldenJson();
  j["gestures"][0]["pca"].erase(1);  // one PCA for two modalities
  EXPECT_THAT(ParseError(j), HasSubstr("gesture line: expected 2 PCAs"));
  j = GoldenJson();
  j["gestures"][1]["thresholds"][2]["subset"] = 1;
  EXPECT_THAT(ParseError(j), HasSubstr("gesture wave: threshold 2 expected subset 3"));
  j = GoldenJson();
  j["gestures"][1]["name"] = "line";
  EXPECT_THAT(ParseError(j), HasSubstr("gesture line: the name is used twice"));
  j = GoldenJson();
  j["modalities"][1]["sigma_max"] = 1.0;  // below sigma_min 1.5
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/modalities/1"));
  j = GoldenJson();
  j["gestures"][1]["pca"][1]["whiten"] = true;
  EXPECT_THAT(ParseError(j), HasSubstr("gesture wave: PCA of modality joints is whitened"));
  j = GoldenJson();
  j["frames"] = 4;  // the mean trajectories have 3 frames
  EXPECT_THAT(ParseError(j), HasSubstr("mean_scores"));
  j = GoldenJson();
  j["gestures"][0]["start"] = {1.0, 2.0, 3.0};  // 4 channels
  EXPECT_THAT(ParseError(j), HasSubstr("gesture line: expected a finite start of 4 values"));
  j = GoldenJson();
  j["gestures"][0]["time_means"] = {0.5};  // 2 states
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/gestures/0/time_means"));
  j = GoldenJson();
  j["gestures"][1]["time_variances"][0] = 0.0;
  EXPECT_THAT(ParseError(j), HasSubstr("m.json:/gestures/1/time_variances"));
}

TEST(ImitationModelDescriptionTest, SaysWhatTheFileHolds) {
  const Json d = ImitationModelDescription("m.json", Golden());
  EXPECT_EQ(d["kind"], "imitation");
  EXPECT_EQ(d["frames"], 3);
  EXPECT_EQ(d["modalities"][0]["name"], "hand");
  EXPECT_EQ(d["gestures"][1]["states"], 1);
  EXPECT_EQ(d["gestures"][1]["components"]["hand"], 2);
  EXPECT_EQ(d["gestures"][0]["components"]["joints"], 1);
}

}  // namespace
}  // namespace apprentice::io
