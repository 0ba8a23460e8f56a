// SPDX-License-Identifier: Apache-2.0
// `apprentice results table`: several evaluation result files (written by
// `apprentice eval --json`) as one comparison table, the way docs/results.md
// shows them. Front-end formatting only: the scores are read, never computed.

#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/json.h"
#include "context.h"

namespace apprentice::cli {
namespace {

// A score as a percentage with one decimal, or "–" when the file lacks it.
std::string Percent(const io::JsonValue& overall, std::string_view key) {
  const auto v = overall.Find(key);
  if (!v) return "–";
  return fmt::format("{:.1f}", 100.0 * v->Number());
}

std::string Seconds(const io::JsonValue& root) {
  const auto seconds = root.Find("seconds");
  if (!seconds || !seconds->is_object()) return "–";
  const auto total = seconds->Find("total");
  return total ? fmt::format("{:.1f}", total->Number()) : "–";
}

// The method with what distinguishes its variants: the HMM's emission,
// duration model, weight, decode rule and pseudo-count for svm-hmm (or
// "selected" when a bare svm-hmm chose them per fold), and the feature options
// that differ from the defaults (set, scaling, per-trial normalisation, context).
std::string MethodLabel(const io::JsonValue& root) {
  std::string label = root.At("method").String();
  const auto configuration = root.Find("configuration");
  if (!configuration || !configuration->is_object()) return label;
  std::vector<std::string> parts;
  if (const auto hmm = configuration->Find("hmm"); hmm && hmm->is_object() && label == "svm-hmm") {
    if (const auto e = hmm->Find("emission")) parts.push_back(e->String());
    if (const auto d = hmm->Find("duration")) parts.push_back(d->String());
    if (hmm->Find("selected_per_fold")) parts.push_back("selected");
    if (const auto w = hmm->Find("emission_weight"))
      parts.push_back(fmt::format("w {}", w->Number()));
    if (const auto r = hmm->Find("decode"); r && r->String() != "viterbi") {
      parts.push_back(r->String());
    }
    if (const auto pc = hmm->Find("transition_pseudo_count"); pc && pc->Number() != 1.0) {
      parts.push_back(fmt::format("pc {}", pc->Number()));
    }
  }
  if (const auto features = configuration->Find("features"); features && features->is_object()) {
    if (const auto set = features->Find("set"); set && set->String() != "seed001") {
      parts.push_back(set->String());
    }
    if (const auto sc = features->Find("scaling"); sc && sc->String() != "min-max") {
      parts.push_back("scaling " + sc->String());
    }
    if (const auto tn = features->Find("trial_normalisation"); tn && tn->String() != "none") {
      parts.push_back("trial " + tn->String());
    }
    if (const auto ctx = features->Find("context_offsets"); ctx && ctx->is_array()) {
      std::string offsets;
      for (size_t i = 0; i < ctx->ArraySize(); ++i) {
        offsets += (i ? "," : "") + fmt::format("{}", ctx->At(i).Int());
      }
      if (!offsets.empty()) parts.push_back("context " + offsets);
    }
  }
  if (parts.empty()) return label;
  std::string joined;
  for (const auto& p : parts) joined += (joined.empty() ? "" : ", ") + p;
  return fmt::format("{} ({})", label, joined);
}

}  // namespace

void AddResultsCommands(CLI::App& app, Context& /*context*/) {
  CLI::App* results = app.add_subcommand("results", "Compare evaluation result files");
  auto files = std::make_shared<std::vector<std::string>>();
  CLI::App* table = results->add_subcommand(
      "table", "Print result files (apprentice eval --json) as one Markdown table");
  table->footer(R"(Segmentation results show frame accuracy, edit score and F1@{10,25,50};
classification results show accuracy and balanced accuracy; all in percent.

Examples:
  apprentice results table build/eval/results/*.json)");
  table->add_option("FILE", *files, "Result files")->required();
  table->callback([files] {
    std::vector<std::string> segmentation;
    std::vector<std::string> classification;
    for (const std::string& path : *files) {
      const io::JsonDocument doc = io::ReadJsonFile(path);
      const io::JsonValue root = doc.root();
      if (root.At("format").String() != "apprentice-evaluation") {
        root.At("format").Fail(fmt::format("expected \"apprentice-evaluation\", found \"{}\"",
                                           root.At("format").String()));
      }
      const std::string kind = root.At("kind").String();
      const io::JsonValue overall = root.At("overall");
      const std::string head = fmt::format("| {} | {} | {} ", root.At("dataset").String(),
                                           MethodLabel(root), root.At("protocol").String());
      if (kind == "segmentation") {
        segmentation.push_back(fmt::format(
            "{}| {} | {} | {} | {} | {} | {} |", head, Percent(overall, "frame_accuracy"),
            Percent(overall, "edit_score"), Percent(overall, "f1_10"), Percent(overall, "f1_25"),
            Percent(overall, "f1_50"), Seconds(root)));
      } else if (kind == "classification") {
        classification.push_back(fmt::format("{}| {} | {} | {} |", head,
                                             Percent(overall, "accuracy"),
                                             Percent(overall, "balanced_accuracy"), Seconds(root)));
      } else {
        root.At("kind").Fail(
            fmt::format("expected \"segmentation\" or \"classification\", found \"{}\"", kind));
      }
    }
    if (!segmentation.empty()) {
      fmt::print(
          "| dataset | method | protocol | accuracy | edit | F1@10 | F1@25 | F1@50 | seconds |\n");
      fmt::print("|---|---|---|---|---|---|---|---|---|\n");
      for (const auto& row : segmentation) fmt::print("{}\n", row);
    }
    if (!classification.empty()) {
      if (!segmentation.empty()) fmt::print("\n");
      fmt::print("| dataset | method | protocol | accuracy | balanced accuracy | seconds |\n");
      fmt::print("|---|---|---|---|---|---|\n");
      for (const auto& row : classification) fmt::print("{}\n", row);
    }
  });
}

}  // namespace apprentice::cli
