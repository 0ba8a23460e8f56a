// SPDX-License-Identifier: Apache-2.0
// `apprentice eval DATASET --method M --protocol P`: option parsing and
// printing only; the runner is recognition::EvaluateSegmentation (per-frame
// recognition) or recognition::EvaluateClassification (one class per series).

#include <omp.h>

#include <algorithm>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/error.h"
#include "apprentice/eval/evaluation_result.h"
#include "apprentice/imitation/imitation.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/recognition/evaluation.h"
#include "apprentice/recognition/isolated.h"
#include "apprentice/report/evaluation_report.h"
#include "context.h"
#include "hmm_options.h"
#include "paths.h"
#include "svm_hmm_flags.h"

namespace apprentice::cli {
namespace {

std::string Percent(double fraction) { return fmt::format("{:.1f}", 100 * fraction); }

std::vector<std::string> ScoreRow(const std::string& name, const eval::SegmentationScores& s) {
  return {name,
          std::to_string(s.trials),
          std::to_string(s.labelled_frames),
          Percent(s.frame_accuracy),
          Percent(s.edit_score),
          Percent(s.f1_10),
          Percent(s.f1_25),
          Percent(s.f1_50)};
}

// Every method eval runs: the library's two lists, per-frame ones first.
std::vector<std::string> Methods() {
  std::vector<std::string> all = recognition::SegmentationMethodNames();
  for (std::string& m : recognition::ClassificationMethodNames()) all.push_back(std::move(m));
  return all;
}

std::string OptionalPercent(const std::optional<double>& fraction) {
  return fraction ? Percent(*fraction) : "-";
}

std::string Auroc(const std::optional<double>& auroc) {
  return auroc ? fmt::format("{:.3f}", *auroc) : "-";
}

std::vector<std::string> OpenSetRow(const std::string& name, const std::string& unknown_classes,
                                    const eval::OpenSetScores& s) {
  return {name,
          unknown_classes,
          std::to_string(s.known),
          std::to_string(s.unknown),
          Auroc(s.roc.auroc),
          Percent(s.accuracy),
          OptionalPercent(s.known_accuracy),
          OptionalPercent(s.known_rejection_rate),
          OptionalPercent(s.unknown_rejection_rate)};
}

// The open-set table: per fold and pooled.
void PrintOpenSet(const eval::ClassificationResult& r) {
  std::vector<std::vector<std::string>> rows;
  for (const auto& f : r.folds) {
    std::vector<std::string> names;
    for (int32_t c : f.open_set->unknown_classes) names.push_back(r.vocabulary.Name(c));
    rows.push_back(
        OpenSetRow(f.name, fmt::format("{}", fmt::join(names, " ")), f.open_set->scores));
  }
  rows.push_back(OpenSetRow("overall", "", r.open_set->overall));
  fmt::print(
      "open set ({} held out per fold, rule {}): accuracy at the operating point, "
      "percent\n{}",
      r.open_set->held_out, r.open_set->rule,
      FormatTable({"fold", "unknown classes", "known", "unknown", "AUROC", "accuracy", "known acc.",
                   "known rej.", "unknown rej."},
                  rows));
}

}  // namespace

void AddEvalCommands(CLI::App& app, Context& context) {
  struct Options {
    std::string dataset, method = "svm-hmm", protocol, level = "gesture", json, report;
    std::string cache;
    SvmHmmFlags svm;
    uint64_t seed = 0;
    std::string label_key = "class", timeline;
    std::string top_level, hhmm_emission = "gaussian-diag", shared = "auto";
    bool semi_supervised = false;
    int em_iterations = 0;
    std::string primitive_states;
    double train_rate = 0.0, test_rate = 0.0;
    int open_set = 0;
    double rejection_quantile = 0.05;
    // imitation (the names and defaults of 'imitate fit').
    std::string modalities, from, states = "1..20", topology = "left-right", rule = "margin";
    int64_t frames = 100;
    bool no_shift = false;
    double pca_variance = 0.8, variance_floor = 1e-4;
    int restarts = 1;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Evaluate a recognition method on a dataset by cross-validation (JSON + HTML report)");
  cmd->footer(R"(Methods (per-frame recognition, scored as the action-segmentation literature):
  svm               per-frame RBF SVM (seed 001 §3.1), (C, gamma) by grouped inner CV
  svm-hmm           SVM + one HMM over the actions (seed 001 §3.2); bare = the best
                    configuration: scaled likelihoods, fitted durations, and the emission
                    weight, decode rule and transition pseudo-count chosen per fold by
                    inner cross-validation on the training subjects; any of --emission,
                    --duration, --decode, --emission-weight, --transition-pseudo-count
                    fixes a variant (unset ones: scaled, fitted, viterbi, 0.3, 1)
  hmm-network       per-action left-to-right Gaussian HMMs (BIC sizes) in a grammar network
  gmm-hmm-network   the same with Gaussian-mixture states
  hhmm              two-level hierarchical HMM (seed 000): --level L primitives (shared
                    across activities: --shared), --top-level T activities; both levels
                    decoded and scored (the result's top_level)
  hhmm-svm          the HHMM over the SVM's per-frame decisions (seed 000 §8 hybrid)
Methods (one class per series, --label-key): svm-summary, hmm-class, imitation.
  imitation         seed 002: per gesture a PCA per modality (--modalities) and one HMM
                    by BIC, fitted as 'imitate fit' on the training series; the test
                    series recognised from the --from modalities only
  --open-set K (hmm-class, imitation): recognition with rejection; K classes held out
                    of each fold's training are the unknowns; AUROC, ROC and the accuracy
                    at the operating point (hmm-class: per-model threshold at
                    --rejection-quantile; imitation: the --rule of docs/imitation.md
                    section 5)
Protocols: louo (leave one user out: needs a subject per demonstration), loso (leave one
supertrial out: needs trial indices), kfold:K (K <= the demonstrations), split (metadata
split = train / test). A protocol the dataset cannot split is refused (exit 3) with the
protocols that can.
Prints overall and per-fold metrics (percent); --json writes them as fractions.

Examples:
  apprentice eval jigsaws-kt --method svm-hmm --protocol louo --json kt.json --report kt.html
  apprentice eval jigsaws-kt --method svm --cache /tmp/svm-cache --features slave+master
  apprentice eval jigsaws-all --method hhmm --level gesture --top-level task --protocol louo
  apprentice eval seed002 --method imitation --protocol split \
      --modalities hand='hand_*',joints='joint_*' --from hand --open-set 1)");
  cmd->add_option("DATASET", o->dataset, "Dataset folder")->required();
  cmd->add_option("--method", o->method, fmt::format("{}", fmt::join(Methods(), ", ")))
      ->capture_default_str();
  cmd->add_option("--protocol", o->protocol,
                  fmt::format("{} (default {}); isolated methods: {} (default {})",
                              fmt::join(recognition::SegmentationProtocolNames(), ", "),
                              recognition::SegmentationProtocolNames().front(),
                              fmt::join(recognition::ClassificationProtocolNames(), ", "),
                              recognition::ClassificationProtocolNames().front()));
  cmd->add_option("--level", o->level, "Label level to recognise")->capture_default_str();
  cmd->add_option("--label-key", o->label_key,
                  "svm-summary / hmm-class / imitation: metadata key of the class")
      ->capture_default_str();
  cmd->add_option("--json", o->json, "Write the result JSON here ('-' = stdout)");
  cmd->add_option("--report", o->report, "Write the HTML report here");
  cmd->add_option("--timeline", o->timeline,
                  "Trial shown in the report's timeline (default: first)");
  cmd->add_option("--cache", o->cache, "Cache the SVMs' outputs per fold in this folder");
  AddSvmHmmFlags(cmd, o->svm, true);
  cmd->add_option("--top-level", o->top_level,
                  "hhmm, hhmm-svm: the label level of the activities above --level");
  cmd->add_option("--hhmm-emission", o->hhmm_emission,
                  "hhmm: gaussian-diag, gaussian-full, gmm-diag:K or gmm-full:K")
      ->capture_default_str();
  cmd->add_option("--shared", o->shared,
                  "hhmm, hhmm-svm: primitives tied across activities: auto (every label of "
                  "--level seen under 2+ activities) or a comma-separated list")
      ->capture_default_str();
  cmd->add_option("--em-iterations", o->em_iterations,
                  "hhmm, hhmm-svm: EM updates after the estimate from labels")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd->add_flag("--semi-supervised", o->semi_supervised,
                "hhmm, hhmm-svm: EM with the activity labels only (primitives latent)");
  cmd->add_option("--primitive-states", o->primitive_states,
                  "hhmm, hhmm-svm: production states per primitive: N (1 = seed 000; N > 1 a "
                  "left-to-right sub-chain), or fitted[:N] (per primitive from its training "
                  "runs' durations, at most N = 30); default 1 for hhmm, fitted for hhmm-svm")
      ->check(PrimitiveStatesValidator());
  cmd->add_option("--train-rate", o->train_rate,
                  "Missing data (seed 000 §9.1): training trials keep random frames at about "
                  "this rate in Hz, at least one per label run (0 = all)")
      ->capture_default_str();
  cmd->add_option("--test-rate", o->test_rate,
                  "Test trials keep every k-th frame, k = stream rate / this rate in Hz (0 = all)")
      ->capture_default_str();
  cmd->add_option("--open-set", o->open_set,
                  "hmm-class, imitation: hold K classes out of each fold's training (rotated "
                  "over the folds from --seed) and score recognition with rejection; 1 <= K <= "
                  "classes - 1 (0 = closed set)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  CLI::Option* rejection_quantile = cmd->add_option(
      "--rejection-quantile", o->rejection_quantile,
      "--open-set: hmm-class: a class's threshold is this quantile of its training series' "
      "per-frame log-likelihoods (default 0.05); imitation: the thresholds' quantile of the "
      "leave-one-out values (default 0.1, as 'imitate fit --reject-quantile'); in [0, 1)");
  const std::vector<CLI::Option*> imitation_only = {
      cmd->add_option("--modalities", o->modalities,
                      "imitation: NAME=GLOB,... as 'imitate fit' (default: one modality of all "
                      "primary-stream channels)"),
      cmd->add_option("--from", o->from,
                      "imitation: the modalities observed at test time, separated by ',' "
                      "(default: all)"),
      cmd->add_option("--frames", o->frames, "imitation: frames after time normalisation")
          ->check(CLI::Range(int64_t{2}, int64_t{100000}))
          ->capture_default_str(),
      cmd->add_flag("--no-shift", o->no_shift,
                    "imitation: keep the demonstrations where they are (default: subtract "
                    "each one's first frame per modality)"),
      cmd->add_option("--pca-variance", o->pca_variance,
                      "imitation: keep the fewest PCA components explaining more than this "
                      "fraction")
          ->check(CLI::Range(1e-9, 1.0))
          ->capture_default_str(),
      cmd->add_option("--states", o->states, "imitation: state counts for BIC: MIN..MAX or N")
          ->capture_default_str(),
      cmd->add_option("--topology", o->topology,
                      "imitation: ergodic, left-right or left-right:MAXJUMP")
          ->capture_default_str(),
      cmd->add_option("--restarts", o->restarts,
                      "imitation: Baum-Welch starts per state count (best kept)")
          ->check(CLI::Range(1, 1000))
          ->capture_default_str(),
      cmd->add_option("--variance-floor", o->variance_floor,
                      "imitation: smallest state variance, relative to the modalities' mean "
                      "PCA variance")
          ->check(CLI::Range(1e-12, 0.999999))
          ->capture_default_str(),
      cmd->add_option("--rule", o->rule,
                      "imitation --open-set: rejection rule margin (likelihood and margin over "
                      "the second model; seed 002) or likelihood")
          ->capture_default_str(),
  };
  cmd->add_option("--seed", o->seed, "Seed of kfold shuffles, Platt folds, HMM starts, --open-set")
      ->capture_default_str();
  cmd->callback([&context, o, rejection_quantile, imitation_only] {
    RefuseInputsAsOutputs({{"--json", o->json}, {"--report", o->report}, {"--cache", o->cache}},
                          InputFiles(o->dataset));
    const Dataset d = io::LoadDataset(o->dataset, {.reporter = context.reporter});
    const int threads = context.threads > 0 ? context.threads : omp_get_max_threads();
    const std::vector<std::string> methods = Methods();
    if (std::find(methods.begin(), methods.end(), o->method) == methods.end()) {
      throw InvalidArgument(fmt::format("--method {}: expected one of {}", QuoteFound(o->method),
                                        fmt::join(methods, ", ")));
    }
    if (o->method != "imitation") {
      for (const CLI::Option* option : imitation_only) {
        if (option->count() > 0) {
          throw InvalidArgument(fmt::format("{}: expected --method imitation, found {}",
                                            option->get_name(), QuoteFound(o->method)));
        }
      }
    }
    const std::vector<std::string> isolated = recognition::ClassificationMethodNames();
    if (std::find(isolated.begin(), isolated.end(), o->method) != isolated.end()) {
      recognition::ClassificationEvalOptions c;
      c.method = o->method;
      if (!o->protocol.empty()) c.protocol = o->protocol;
      c.label_key = o->label_key;
      c.seed = o->seed;
      if (rejection_quantile->count() > 0 && o->open_set == 0) {
        throw InvalidArgument(
            "--rejection-quantile: expected --open-set K, found a closed-set run");
      }
      c.open_set = o->open_set;
      c.rejection_quantile = o->rejection_quantile;
      if (o->method == "imitation") {
        c.imitation.modalities = imitation::ParseModalities(o->modalities);
        c.imitation.from = SplitList("--from", "modality names", o->from);
        const auto [lo, hi] = ParseStateRange(o->states);
        const TopologyOption topology = ParseTopology(o->topology);
        imitation::FitOptions& f = c.imitation.fit;
        f.frames = o->frames;
        f.shift_start = !o->no_shift;
        f.pca_variance = o->pca_variance;
        f.min_states = lo;
        f.max_states = hi;
        f.topology = topology.ergodic ? train::Topology::kErgodic : train::Topology::kLeftToRight;
        f.max_jump = topology.max_jump;
        f.restarts = o->restarts;
        f.relative_variance_floor = o->variance_floor;
        f.rule = imitation::ParseRejectionRule(o->rule);
        if (rejection_quantile->count() > 0) f.reject_quantile = o->rejection_quantile;
      }
      c.threads = threads;
      c.command_line = context.command_line;
      c.reporter = context.reporter;
      c.communicator = context.communicator;
      const eval::ClassificationResult r = recognition::EvaluateClassification(d, c);
      if (!context.writes()) return;  // Rank 0 alone writes (docs/distributed.md).
      if (!o->json.empty()) WriteJsonOutput(o->json, eval::ToJson(r));
      if (!o->report.empty()) report::WriteReport(o->report, r);
      if (o->json == "-" || context.quiet) return;
      std::vector<std::vector<std::string>> rows;
      for (const auto& f : r.folds) {
        rows.push_back({f.name, std::to_string(f.scores.series), Percent(f.scores.accuracy),
                        Percent(f.scores.balanced_accuracy)});
      }
      rows.push_back({"overall", std::to_string(r.overall.series), Percent(r.overall.accuracy),
                      Percent(r.overall.balanced_accuracy)});
      fmt::print("{} on {} ({}), percent{}\n{}", r.method, r.dataset, r.protocol,
                 r.open_set ? " (closed-set scores: a rejected or unknown series is wrong)" : "",
                 FormatTable({"fold", "series", "accuracy", "balanced"}, rows));
      if (r.open_set) PrintOpenSet(r);
      return;
    }
    if (o->open_set != 0 || rejection_quantile->count() > 0) {
      throw InvalidArgument(fmt::format(
          "--open-set and --rejection-quantile: expected --method hmm-class or imitation, found {}",
          QuoteFound(o->method)));
    }
    recognition::SegmentationEvalOptions s;
    s.method = o->method;
    if (!o->protocol.empty()) s.protocol = o->protocol;
    s.level = o->level;
    s.features = FeatureOptionsOf(o->svm);
    s.subsample = o->svm.subsample;
    s.downsampling = {.train_rate_hz = o->train_rate, .test_rate_hz = o->test_rate};
    s.seed = o->seed;
    s.threads = threads;
    s.cache_dir = o->cache;
    s.command_line = context.command_line;
    s.reporter = context.reporter;
    s.communicator = context.communicator;
    if (HasDecoderVariant(o->svm, o->method != "hhmm-svm")) {
      if (o->method != "svm-hmm") {
        throw InvalidArgument(fmt::format(
            "--emission, --duration, --decode, --emission-weight and --transition-pseudo-count: "
            "expected "
            "--method svm-hmm, found {}",
            QuoteFound(o->method)));
      }
      s.hmm = DecoderVariantOf(o->svm);
    }
    const bool two_level = o->method == "hhmm" || o->method == "hhmm-svm";
    if (!two_level && (!o->top_level.empty() || o->semi_supervised || o->em_iterations != 0 ||
                       !o->primitive_states.empty() || o->shared != "auto" ||
                       o->hhmm_emission != "gaussian-diag")) {
      throw InvalidArgument(fmt::format(
          "--top-level, --hhmm-emission, --shared, --em-iterations, --semi-supervised and "
          "--primitive-states: expected --method hhmm or hhmm-svm, found {}",
          QuoteFound(o->method)));
    }
    if (two_level) {
      s.top_level = o->top_level;
      s.hhmm.emission = recognition::ParseHhmmEmission(o->hhmm_emission);
      s.hhmm.layout = recognition::ParseSharedPrimitives(o->shared);
      recognition::ParsePrimitiveStates(!o->primitive_states.empty()
                                            ? o->primitive_states
                                            : (o->method == "hhmm-svm" ? "fitted" : "1"),
                                        s.hhmm.layout);
      if (o->svm.emission_weight) {
        s.hhmm.emission_weight = *o->svm.emission_weight;
        s.hhmm_decoder_fixed = true;
      }
      s.hhmm.iterations = o->em_iterations;
      s.hhmm.semi_supervised = o->semi_supervised;
    }
    const eval::SegmentationResult r = recognition::EvaluateSegmentation(d, s);
    if (!context.writes()) return;  // Rank 0 alone writes (docs/distributed.md).
    if (!o->json.empty()) WriteJsonOutput(o->json, eval::ToJson(r));
    if (!o->report.empty()) report::WriteReport(o->report, r, o->timeline);
    if (o->json == "-" || context.quiet) return;
    std::vector<std::vector<std::string>> rows;
    for (const auto& f : r.folds) rows.push_back(ScoreRow(f.name, f.scores));
    rows.push_back(ScoreRow("overall", r.overall));
    fmt::print(
        "{} on {} ({}, level {}), percent\n{}", r.method, r.dataset, r.protocol, r.level,
        FormatTable({"fold", "trials", "frames", "accuracy", "edit", "F1@10", "F1@25", "F1@50"},
                    rows));
    std::string time;
    for (const auto& [k, v] : r.seconds)
      time += fmt::format("{}{} {:.1f} s", time.empty() ? "" : ", ", k, v);
    if (r.top_level) {
      const eval::SegmentationLevelResult& top = *r.top_level;
      std::vector<std::vector<std::string>> top_rows;
      for (size_t f = 0; f < r.folds.size(); ++f) {
        top_rows.push_back(ScoreRow(r.folds[f].name, top.fold_scores[f]));
      }
      top_rows.push_back(ScoreRow("overall", top.overall));
      const auto trial_accuracy = eval::MajorityLabelAccuracy(top.trials, top.vocabulary);
      fmt::print(
          "top level {}: trial accuracy {}, percent\n{}", top.level,
          trial_accuracy ? Percent(*trial_accuracy) + " %" : eval::NoTrialAccuracyReason(top.level),
          FormatTable({"fold", "trials", "frames", "accuracy", "edit", "F1@10", "F1@25", "F1@50"},
                      top_rows));
    }
    fmt::print("time: {}\n", time);
  });
}

}  // namespace apprentice::cli
