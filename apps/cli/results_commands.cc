// SPDX-License-Identifier: Apache-2.0
// `apprentice results table|select|spread`: several evaluation result files (written by
// `apprentice eval --json`) as one comparison table, the way docs/results.md
// shows them. Front-end formatting only: the scores are read, never computed.

#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/eval/evaluation_result.h"
#include "apprentice/eval/fold_selection.h"
#include "apprentice/eval/segmentation_metrics.h"
#include "apprentice/io/json.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

// A score as a percentage with one decimal, or "-" when the file lacks it.
std::string Percent(const io::JsonValue& overall, std::string_view key) {
  const auto v = overall.Find(key);
  if (!v) return "–";
  return fmt::format("{:.1f}", 100.0 * v->Number());
}

// As Percent, "-" also for a null member (a rate whose series are absent).
std::string OptionalPercent(const io::JsonValue& object, std::string_view key) {
  const auto v = object.Find(key);
  return v && !v->is_null() ? Percent(object, key) : "–";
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
// that differ from the defaults (set, scaling, per-trial normalisation, context,
// the SVM's frame subsampling).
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
      std::string part = "trial " + tn->String();
      if (const auto ch = features->Find("trial_normalisation_channels"); ch && ch->is_array()) {
        for (size_t i = 0; i < ch->ArraySize(); ++i) part += (i ? "," : " ") + ch->At(i).String();
      }
      parts.push_back(part);
    }
    if (const auto ctx = features->Find("context_offsets"); ctx && ctx->is_array()) {
      std::string offsets;
      for (size_t i = 0; i < ctx->ArraySize(); ++i) {
        offsets += (i ? "," : "") + fmt::format("{}", ctx->At(i).Int());
      }
      if (!offsets.empty()) parts.push_back("context " + offsets);
    }
  }
  if (const auto hhmm = configuration->Find("hhmm"); hhmm && hhmm->is_object()) {
    if (const auto e = hhmm->Find("emission");
        e && e->String() != "gaussian-diag" && label == "hhmm") {
      parts.push_back(e->String());
    }
    if (const auto n = hhmm->Find("iterations"); n && n->Int() > 0) {
      parts.push_back(fmt::format("EM {}", n->Int()));
    }
    if (const auto semi = hhmm->Find("semi_supervised"); semi && semi->Bool()) {
      parts.push_back("semi-supervised");
    }
    const auto fitted = hhmm->Find("fitted_states");
    if (const auto n = hhmm->Find("primitive_states"); fitted && fitted->Bool() && n) {
      parts.push_back(fmt::format("fitted chains of at most {} states", n->Int()));
    } else if (n && n->Int() > 1) {
      parts.push_back(fmt::format("{} states per primitive", n->Int()));
    }
  }
  if (const auto d = configuration->Find("downsampling"); d && d->is_object()) {
    if (const auto r = d->Find("train_rate_hz"); r && r->Number() > 0) {
      parts.push_back(fmt::format("train {} Hz", r->Number()));
    }
    if (const auto r = d->Find("test_rate_hz"); r && r->Number() > 0) {
      parts.push_back(fmt::format("test {} Hz", r->Number()));
    }
  }
  if (const auto sub = configuration->Find("subsample"); sub && sub->Int() != 6) {
    parts.push_back(fmt::format("subsample {}", sub->Int()));
  }
  if (parts.empty()) return label;
  std::string joined;
  for (const auto& p : parts) joined += (joined.empty() ? "" : ", ") + p;
  return fmt::format("{} ({})", label, joined);
}

}  // namespace

void AddResultsCommands(CLI::App& app, Context& /*context*/) {
  CLI::App* results = app.add_subcommand("results", "Compare evaluation result files");
  results->footer(R"(FILEs are result files of 'apprentice eval --json'.

Examples:
  apprentice results table build/eval/results/*.json
  apprentice results select np-default.json np-ztrial-context.json --json np-nested.json
Run 'apprentice results COMMAND --help' for a command's options and examples.)");
  auto files = std::make_shared<std::vector<std::string>>();
  CLI::App* table = results->add_subcommand(
      "table", "Print result files (apprentice eval --json) as one Markdown table");
  table->footer(R"(Segmentation results show frame accuracy, edit score and F1@{10,25,50};
two-level results (hhmm, hhmm-svm) also a second table with their top level's trial
accuracy (only when every trial holds one top label, e.g. a JIGSAWS task; "-" with a
note when trials hold several, e.g. seed 000's activities) and scores; classification
results show accuracy and balanced accuracy, and open-set ones (eval --open-set K) a
further table with the AUROC and the scores at the operating point; all in percent.

Examples:
  apprentice results table build/eval/results/*.json)");
  table->add_option("FILE", *files, "Result files")->required();
  table->callback([files] {
    std::vector<std::string> segmentation, top_level;
    std::vector<std::string> classification, open_set;
    bool trial_accuracy_absent = false;
    for (const std::string& path : *files) {
      const io::JsonDocument doc = io::ReadJsonFile(path);
      const io::JsonValue root = doc.root();
      eval::CheckEvaluationHeader(root);
      const std::string kind = root.At("kind").String();
      const io::JsonValue overall = root.At("overall");
      const std::string head = fmt::format("| {} | {} | {} ", root.At("dataset").String(),
                                           MethodLabel(root), root.At("protocol").String());
      if (kind == "segmentation") {
        segmentation.push_back(fmt::format(
            "{}| {} | {} | {} | {} | {} | {} |", head, Percent(overall, "frame_accuracy"),
            Percent(overall, "edit_score"), Percent(overall, "f1_10"), Percent(overall, "f1_25"),
            Percent(overall, "f1_50"), Seconds(root)));
        if (const auto top = root.Find("top_level")) {
          const io::JsonValue t = top->At("overall");
          trial_accuracy_absent = trial_accuracy_absent || !top->Find("trial_accuracy");
          top_level.push_back(fmt::format(
              "{}| {} above {} | {} | {} | {} | {} | {} | {} | {} |", head,
              top->At("level").String(), root.At("level").String(), Percent(*top, "trial_accuracy"),
              Percent(t, "frame_accuracy"), Percent(t, "edit_score"), Percent(t, "f1_10"),
              Percent(t, "f1_25"), Percent(t, "f1_50"), Percent(overall, "frame_accuracy")));
        }
      } else if (kind == "classification") {
        const auto open = overall.Find("open_set");
        // An open-set run's closed-set scores count rejections as wrong: say
        // so in its label, and give its open-set scores a table of their own.
        const std::string row_head =
            open ? fmt::format("| {} | {} (open set {}) | {} ", root.At("dataset").String(),
                               MethodLabel(root), open->At("held_out").Number(),
                               root.At("protocol").String())
                 : head;
        classification.push_back(fmt::format("{}| {} | {} | {} |", row_head,
                                             Percent(overall, "accuracy"),
                                             Percent(overall, "balanced_accuracy"), Seconds(root)));
        if (open) {
          const auto auroc = open->Find("auroc");
          open_set.push_back(fmt::format(
              "{}| {} | {} | {} | {} | {} | {} | {} |", head, open->At("held_out").Number(),
              overall.At("rejection_threshold_rule").String(),
              auroc && !auroc->is_null() ? fmt::format("{:.3f}", auroc->Number()) : "–",
              Percent(*open, "accuracy"), OptionalPercent(*open, "known_accuracy"),
              OptionalPercent(*open, "known_rejection_rate"),
              OptionalPercent(*open, "unknown_rejection_rate")));
        }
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
    if (!top_level.empty()) {
      fmt::print(
          "\nTwo-level methods, the top level:\n\n| dataset | method | protocol | level | trial "
          "accuracy | accuracy | edit | F1@10 | F1@25 | F1@50 | lower level accuracy |\n");
      fmt::print("|---|---|---|---|---|---|---|---|---|---|---|\n");
      for (const auto& row : top_level) fmt::print("{}\n", row);
      // The result files leave trial_accuracy out when it means nothing.
      if (trial_accuracy_absent) {
        fmt::print(
            "\nTrial accuracy -: the held-out trials hold several labels of the top level each "
            "(a sequence of activities), so a trial has no single label to recognise.\n");
      }
    }
    if (!classification.empty()) {
      if (!segmentation.empty()) fmt::print("\n");
      fmt::print("| dataset | method | protocol | accuracy | balanced accuracy | seconds |\n");
      fmt::print("|---|---|---|---|---|---|\n");
      for (const auto& row : classification) fmt::print("{}\n", row);
    }
    if (!open_set.empty()) {
      fmt::print(
          "\nRecognition with rejection (--open-set K), at the operating point:\n\n| dataset | "
          "method | protocol | K | rule | AUROC | accuracy | known accuracy | known rejected | "
          "unknown rejected |\n");
      fmt::print("|---|---|---|---|---|---|---|---|---|---|\n");
      for (const auto& row : open_set) fmt::print("{}\n", row);
    }
  });

  auto spread_files = std::make_shared<std::vector<std::string>>();
  CLI::App* spread = results->add_subcommand(
      "spread", "Mean, std, min and max of the scores of repeated runs of one evaluation");
  spread->footer(R"(Every FILE must be a segmentation result of the same dataset, method, protocol
and level (typically the same command with other --seed values, e.g. the random
training sets of seed 000 section 9.1). Prints one Markdown row per level and score
(with a top level: its trial accuracy, when every run has one, and scores too), in
percent; std is the sample standard deviation (n - 1).

Examples:
  apprentice results spread build/eval/results/seed000-hhmm-rate3-seed*.json)");
  spread->add_option("FILE", *spread_files, "Result files (apprentice eval --json)")->required();
  spread->callback([spread_files] {
    std::vector<io::JsonDocument> docs;
    for (const std::string& path : *spread_files) docs.push_back(io::ReadJsonFile(path));
    std::vector<io::JsonValue> roots;
    for (const auto& d : docs) roots.push_back(d.root());
    const eval::RunSpread s = eval::SpreadOverRuns(roots);
    auto pct = [](double v) { return fmt::format("{:.1f}", 100.0 * v); };
    fmt::print("{}, {} ({}): {} runs\n\n", roots[0].At("dataset").String(), MethodLabel(roots[0]),
               roots[0].At("protocol").String(), s.runs);
    fmt::print("| level | score | mean | std | min | max |\n|---|---|---|---|---|---|\n");
    bool trial_accuracy = false;
    for (const eval::ScoreSpread& r : s.scores) {
      fmt::print("| {} | {} | {} | {} | {} | {} |\n", r.level, r.metric, pct(r.spread.mean),
                 pct(r.spread.std), pct(r.min), pct(r.max));
      trial_accuracy = trial_accuracy || r.metric == "trial_accuracy";
    }
    if (const auto top = roots[0].Find("top_level"); top && !trial_accuracy) {
      const std::string level = top->At("level").String();
      fmt::print("\ntrial_accuracy of {}: {}.\n", level, eval::NoTrialAccuracyReason(level));
    }
  });

  auto select_files = std::make_shared<std::vector<std::string>>();
  auto select_json = std::make_shared<std::string>();
  CLI::App* select = results->add_subcommand(
      "select",
      "Per fold, take the evaluation whose decoder scored best on the training subjects; pool");
  select->footer(R"(Every FILE must be a bare svm-hmm evaluation of the same dataset, protocol and
folds (typically one per feature configuration). For each fold the evaluation
with the largest inner score (folds[].details.hmm_selection: accuracy + edit on
the training subjects' held-out inner groups) is chosen, without looking at the
test fold; the chosen folds' held-out scores are pooled (accuracy over frames,
edit over trials, F1 from summed tp/fp/fn), in percent.

Examples:
  apprentice results select np-default.json np-ztrial-context.json --json np-nested.json)");
  select->add_option("FILE", *select_files, "Result files (apprentice eval --json)")->required();
  select->add_option("--json", *select_json, "Write the choice and pooled scores here");
  select->callback([select_files, select_json] {
    RefuseInputsAsOutputs({{"--json", *select_json}}, *select_files);
    std::vector<io::JsonDocument> docs;
    for (const std::string& path : *select_files) docs.push_back(io::ReadJsonFile(path));
    std::vector<io::JsonValue> roots;
    for (const auto& d : docs) roots.push_back(d.root());
    const eval::FoldSelection s = eval::SelectPerFold(roots);
    const eval::PooledScores& o = s.overall;
    auto pct = [](double v) { return fmt::format("{:.1f}", 100.0 * v); };
    if (!select_json->empty()) {
      io::Json j;
      j["format"] = "apprentice-fold-selection";
      j["version"] = 1;
      io::Json evaluations = io::Json::array();
      for (size_t e = 0; e < roots.size(); ++e) {
        evaluations.push_back({{"file", (*select_files)[e]}, {"method", MethodLabel(roots[e])}});
      }
      j["evaluations"] = std::move(evaluations);
      io::Json folds = io::Json::array();
      for (const auto& f : s.folds) {
        folds.push_back({{"name", f.fold}, {"chosen", f.chosen}, {"inner_scores", f.inner_scores}});
      }
      j["folds"] = std::move(folds);
      j["overall"] = {{"trials", o.trials},
                      {"labelled_frames", o.labelled_frames},
                      {"correct_frames", o.correct_frames},
                      {"frame_accuracy", o.frame_accuracy},
                      {"edit_score", o.edit_score},
                      {"f1_10", o.f1_10},
                      {"f1_25", o.f1_25},
                      {"f1_50", o.f1_50}};
      WriteJsonOutput(*select_json, j);
      if (*select_json == "-") return;
    }
    fmt::print("{} ({}), per fold the evaluation of best inner score:\n",
               roots[0].At("dataset").String(), roots[0].At("protocol").String());
    for (size_t e = 0; e < roots.size(); ++e) {
      fmt::print("  [{}] {}: {}\n", e + 1, (*select_files)[e], MethodLabel(roots[e]));
    }
    fmt::print("\n| fold | chosen | inner scores |\n|---|---|---|\n");
    for (const auto& f : s.folds) {
      std::string inner;
      for (size_t e = 0; e < f.inner_scores.size(); ++e) {
        inner += fmt::format("{}{:.3f}", e ? " " : "", f.inner_scores[e]);
      }
      fmt::print("| {} | [{}] | {} |\n", f.fold, f.chosen + 1, inner);
    }
    fmt::print(
        "\n| pooled | accuracy | edit | F1@10 | F1@25 | F1@50 |\n|---|---|---|---|---|---|\n"
        "| {} trials | {} | {} | {} | {} | {} |\n",
        o.trials, pct(o.frame_accuracy), pct(o.edit_score), pct(o.f1_10), pct(o.f1_25),
        pct(o.f1_50));
  });
}

}  // namespace apprentice::cli
