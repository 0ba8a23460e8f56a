// SPDX-License-Identifier: Apache-2.0
// `apprentice hhmm fit|decode|score`: the two-level hierarchical HMM of seed
// 000 (recognition/hhmm_recognizer.h). The commands parse options, load the
// dataset and the model file, and call the library.

#include <omp.h>

#include <filesystem>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/provenance.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "apprentice/io/folder_transaction.h"
#include "apprentice/io/hhmm_file.h"
#include "apprentice/io/hmm_results.h"
#include "apprentice/io/labels_csv.h"
#include "apprentice/io/sequence_input.h"
#include "apprentice/io/sharded_input.h"
#include "apprentice/recognition/hhmm_recognizer.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

namespace fs = std::filesystem;

struct FitSettings {
  std::string data, level, top_level, shared = "auto", emission = "gaussian-diag", stream, output,
                                      json;
  bool semi_supervised = false;
  bool cut_off = false;
  int iterations = 0;
  std::string primitive_states = "1";
  double variance_floor = 1e-3;
  double emission_weight = 1.0;
  double probability_floor = 1e-6;
  double transition_pseudo_count = 1.0;
  uint64_t seed = 0;
};

struct ApplySettings {
  std::string data, model, stream, out, json;
};

}  // namespace

CLI::Validator PrimitiveStatesValidator() {
  return CLI::Validator(
      [](const std::string& value) {
        try {
          recognition::HhmmLayoutOptions layout;
          recognition::ParsePrimitiveStates(value, layout);
          return std::string();
        } catch (const InvalidArgument& e) {
          return std::string(e.what());
        }
      },
      "N|fitted[:N]");
}

namespace {

// --shared auto | none | G1,G11: the labels tied across activities.
recognition::HhmmLayoutOptions LayoutOf(const FitSettings& s) {
  recognition::HhmmLayoutOptions layout = recognition::ParseSharedPrimitives(s.shared);
  recognition::ParsePrimitiveStates(s.primitive_states, layout);
  return layout;
}

// Runs `f`; the library's InvalidArgument about the data becomes invalid
// input of `file` (exit 3).
template <class F>
auto AsInput(const std::string& file, F&& f) {
  try {
    return f();
  } catch (const InvalidArgument& e) {
    ThrowInputError(Location{.file = file}, e.what());
  }
}

[[noreturn]] void ThrowNotADataset(const std::string& path) {
  throw InvalidArgument(fmt::format(
      "{}: expected a dataset folder (with dataset.json) whose demonstrations are labelled at "
      "--level and --top-level",
      path));
}

io::SequenceInput LoadDatasetInput(const std::string& path, const std::string& stream,
                                   Context& context) {
  io::SequenceInput in = io::LoadSequenceInput(path, stream, context.reporter);
  if (!in.dataset) ThrowNotADataset(path);
  return in;
}

// --level and --top-level name levels of the dataset `d`.
void CheckLevels(const FitSettings& s, const Dataset& d) {
  for (const std::string& level : {s.level, s.top_level}) {
    if (!d.vocabularies().contains(level)) {
      std::string known;
      for (const auto& [name, vocabulary] : d.vocabularies()) {
        known += fmt::format("{}{}", known.empty() ? "" : ", ", name);
      }
      throw InvalidArgument(fmt::format("label level \"{}\" is not in {}, expected one of: {}",
                                        level, s.data, known.empty() ? "(none)" : known));
    }
  }
}

// The trials of `hhmm fit` and the dataset's definitions (its vocabularies).
struct FitInput {
  Dataset definitions;
  recognition::HhmmDatasetTrials trials;
};

// Distributed (mpirun -np N, docs/distributed.md): rank r reads only the
// demonstrations of its chunks (train/sharding.h ShardOf); the others are
// placeholders of no frames and no labels, so a trial keeps its number. A
// bad file or a demonstration without the levels is one rank's: every rank
// throws the lowest rank's error (the lowest file, as one process reports it).
FitInput ReadShardedTrials(const FitSettings& s, Context& context) {
  Communicator& communicator = *context.communicator;
  FitInput out;
  AgreeOnOutcome(communicator, [&] {
    const io::ReadRange range = RankReadRange(context);
    io::SequenceInput in = io::LoadSequenceInput(s.data, s.stream, context.reporter, range);
    if (!in.folder || !fs::exists(fs::path(s.data) / io::kDatasetIndexFile)) {
      ThrowNotADataset(s.data);
    }
    const io::DatasetIndex index = io::ReadDatasetIndex(s.data);
    out.definitions = Dataset(index.name, index.streams, index.levels, {});
    CheckLevels(s, out.definitions);
    const auto [begin, end] = range(index.demonstrations.size());
    recognition::HhmmDatasetTrials local;
    if (in.dataset) {
      std::vector<size_t> all(in.dataset->size());
      std::iota(all.begin(), all.end(), size_t{0});
      local = AsInput(s.data, [&] {
        return recognition::HhmmTrialsOf(*in.dataset, all, s.stream, s.level, s.top_level);
      });
    }
    for (size_t k = 0; k < index.demonstrations.size(); ++k) {
      const bool held = k >= begin && k < end;
      out.trials.frames.push_back(held ? std::move(local.frames[k - begin])
                                       : FrameMatrix(0, in.columns));
      out.trials.primitives.push_back(held ? std::move(local.primitives[k - begin]) : LabelTrack());
      out.trials.activities.push_back(held ? std::move(local.activities[k - begin]) : LabelTrack());
      out.trials.ids.push_back(index.demonstrations[k].id);
    }
  });
  return out;
}

FitInput ReadTrials(const FitSettings& s, Context& context) {
  if (context.processes() > 1) return ReadShardedTrials(s, context);
  io::SequenceInput in = LoadDatasetInput(s.data, s.stream, context);
  CheckLevels(s, *in.dataset);
  std::vector<size_t> all(in.dataset->size());
  std::iota(all.begin(), all.end(), size_t{0});
  FitInput out;
  out.trials = AsInput(s.data, [&] {
    return recognition::HhmmTrialsOf(*in.dataset, all, s.stream, s.level, s.top_level);
  });
  out.definitions = std::move(*in.dataset);
  return out;
}

void RunFit(const FitSettings& s, Context& context) {
  RefuseInputsAsOutputs({{"-o", s.output}, {"--json", s.json}}, InputFiles(s.data));
  recognition::HhmmRecognizerOptions options;
  options.primitive_level = s.level;
  options.activity_level = s.top_level;
  options.layout = LayoutOf(s);
  options.emission = recognition::ParseHhmmEmission(s.emission);
  options.iterations = s.iterations;
  options.semi_supervised = s.semi_supervised;
  options.complete_trials = !s.cut_off;
  options.variance_floor = s.variance_floor;
  options.transition_pseudo_count = s.transition_pseudo_count;
  options.emission_weight = s.emission_weight;
  options.probability_floor = s.probability_floor;
  options.seed = s.seed;
  options.reporter = context.reporter;
  // Distributed (docs/distributed.md): each rank reads its chunks' trials,
  // the estimate's and the E-steps' per-chunk statistics are gathered and
  // merged in chunk order; rank 0 alone writes.
  options.communicator = context.communicator;
  if (s.level == s.top_level) {
    throw InvalidArgument(
        fmt::format("--level and --top-level are both {}, expected two levels", s.level));
  }
  const FitInput in = ReadTrials(s, context);
  const Dataset& d = in.definitions;
  const recognition::HhmmRecognizer r = AsInput(s.data, [&] {
    return recognition::HhmmRecognizer::Fit(in.trials.frames, in.trials.primitives,
                                            in.trials.activities, d.vocabulary(s.level),
                                            d.vocabulary(s.top_level), options);
  });
  if (!context.writes()) return;
  const Provenance provenance =
      CurrentProvenance(context.command_line, s.seed, omp_get_max_threads(), context.processes());
  io::WriteHhmmModel(s.output, r.parameters(), provenance);
  if (!s.json.empty()) WriteJsonOutput(s.json, r.fit_report());
  if (!context.quiet && s.json != "-") {
    const models::HhmmParameters& h = r.parameters();
    int shared = 0;
    for (const auto& p : h.primitives) shared += p.shared ? 1 : 0;
    fmt::print("{} activities ({}), {} primitives ({} shared) over {} trials; wrote {}\n",
               h.activities.size(), s.top_level, h.primitives.size(), shared,
               in.trials.frames.size(), s.output);
  }
}

// The model file and the input, the input's errors first.
struct Applied {
  io::SequenceInput in;
  recognition::HhmmRecognizer recognizer;
};

Applied LoadApplied(const ApplySettings& s, Context& context) {
  io::HhmmModelFile file = io::ReadHhmmModel(s.model);
  io::SequenceInput in = io::LoadSequenceInput(s.data, s.stream, context.reporter);
  recognition::HhmmRecognizer r =
      AsInput(s.model, [&] { return recognition::HhmmRecognizer(std::move(file.hhmm)); });
  return {std::move(in), std::move(r)};
}

void RunScore(const ApplySettings& s, Context& context) {
  std::vector<std::string> inputs = InputFiles(s.data);
  inputs.push_back(s.model);
  RefuseInputsAsOutputs({{"--json", s.json}}, inputs);
  const Applied a = LoadApplied(s, context);
  std::vector<double> ll;
  std::vector<Eigen::Index> frames;
  double total = 0;
  for (size_t k = 0; k < a.in.views.size(); ++k) {
    ll.push_back(AsInput(s.model, [&] { return a.recognizer.LogLikelihood(a.in.views[k]); }));
    frames.push_back(a.in.views[k].rows());
    total += ll.back();
  }
  if (s.json != "-") {
    const auto per_frame = [](double v, int64_t n) {
      return fmt::format("{:.4f}", n > 0 ? v / static_cast<double>(n) : 0.0);
    };
    std::vector<std::vector<std::string>> rows;
    for (size_t k = 0; k < ll.size(); ++k) {
      rows.push_back({a.in.ids[k], fmt::format("{}", frames[k]), fmt::format("{:.4f}", ll[k]),
                      per_frame(ll[k], frames[k])});
    }
    rows.push_back({"total", fmt::format("{}", a.in.frames), fmt::format("{:.4f}", total),
                    per_frame(total, a.in.frames)});
    fmt::print("{}", FormatTable({"demonstration", "frames", "log-likelihood", "per frame"}, rows));
  }
  if (!s.json.empty()) WriteJsonOutput(s.json, io::HmmScoresToJson(a.in.ids, frames, ll, total));
}

void RunDecode(const ApplySettings& s, Context& context) {
  std::error_code ec;
  if (fs::is_directory(s.data, ec) && IsInside(s.out, s.data)) {
    throw InvalidArgument(fmt::format(
        "--out {}: inside the input folder {}, expected a folder outside it (decoding never "
        "writes into its input)",
        s.out, s.data));
  }
  std::vector<std::string> inputs = InputFiles(s.data);
  inputs.push_back(s.model);
  RefuseInputsAsOutputs({{"--out", s.out}}, inputs);
  const Applied a = LoadApplied(s, context);
  const models::HhmmParameters& h = a.recognizer.parameters();
  // The folder appears complete or not at all.
  io::FolderTransaction folder = io::FolderTransaction::Begin(
      s.out, {.existing = io::ExistingFolder::kMerge, .content = "label files"});
  const fs::path out(folder.path());
  for (size_t k = 0; k < a.in.views.size(); ++k) {
    const recognition::HhmmDecoding decoded =
        AsInput(s.model, [&] { return a.recognizer.Decode(a.in.views[k]); });
    const std::pair<const std::string*, const LabelTrack*> levels[] = {
        {&h.primitive_level, &decoded.primitives}, {&h.activity_level, &decoded.activities}};
    for (const auto& [level, track] : levels) {
      const LabelVocabulary& vocabulary = level == &h.primitive_level
                                              ? a.recognizer.primitive_labels()
                                              : a.recognizer.activity_labels();
      const fs::path target = out / (a.in.ids[k] + "." + *level + ".labels.csv");
      fs::create_directories(target.parent_path(), ec);
      if (ec) {
        throw IoError(fmt::format("cannot create folder {}: {}", target.parent_path().string(),
                                  ec.message()));
      }
      io::WriteFileAtomically(target.string(),
                              io::FormatLabelCsv(Segments::FromTrack(*track), vocabulary));
    }
  }
  folder.Commit();
  if (!context.quiet) {
    fmt::print("wrote {} label files ({} and {}) for {} demonstrations to {}\n",
               2 * a.in.views.size(), h.primitive_level, h.activity_level, a.in.views.size(),
               s.out);
  }
}

constexpr const char* kDataHelp = "Dataset folder (with dataset.json)";

void AddFit(CLI::App& hhmm, Context& context) {
  auto o = std::make_shared<FitSettings>();
  CLI::App* fit = hhmm.add_subcommand(
      "fit", "Train a two-level hierarchical HMM on a dataset labelled at two levels");
  fit->footer(R"(Builds the HHMM of seed 000 from the labels: the activities are the labels of
--top-level; each activity's slots are the --level labels seen under it. A --top-level label
named like a --level label is a free primitive (an activity of one slot, as the seed's APPRH
and RETRT). A shared primitive (--shared) has one set of parameters for all its activities; a
label not shared but seen under several activities becomes one primitive per activity
(G3@Suturing), which decodes back to G3. The parameters are estimated from the labelled frames,
then --iterations EM updates refine them: constrained by both levels, or with
--semi-supervised by the activity labels only. Frames are the stream's channels as they are
(make features first with 'apprentice features' if needed). See docs/hhmm.md.

Examples:
  apprentice hhmm fit kt-np --level gesture --top-level task -o hhmm.json
  apprentice hhmm fit kt-np --level gesture --top-level task --shared G1,G11 --iterations 5 -o m.json
  apprentice hhmm fit seed000 --level primitive --top-level activity --emission gmm-diag:2 -o m.json
  apprentice hhmm fit d/ --level gesture --top-level task --semi-supervised --iterations 10 -o m.json)");
  fit->add_option("DATASET", o->data, kDataHelp)->required();
  fit->add_option("--level", o->level, "Label level of the primitives (level 1), e.g. gesture")
      ->required();
  fit->add_option("--top-level", o->top_level, "Label level of the activities (level 2), e.g. task")
      ->required();
  fit->add_option("--shared", o->shared,
                  "Primitives tied across activities: auto (every label seen under 2+ "
                  "activities), none, or labels separated by ','")
      ->capture_default_str();
  fit->add_option("--emission", o->emission,
                  "gaussian-diag, gaussian-full, gmm-diag:K, gmm-full:K, categorical, "
                  "product-categorical, classifier-posterior (one column of classes) or "
                  "scaled-posterior (one column of class posteriors per label of --level)")
      ->capture_default_str();
  fit->add_option("--iterations", o->iterations,
                  "EM updates after the estimate from labels (0 = the estimate only)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  fit->add_flag("--semi-supervised", o->semi_supervised,
                "EM with the activity labels only (the primitives are latent)");
  fit->add_flag("--cut-off-trials", o->cut_off,
                "Trials may stop in any state (streams): no end probabilities at the top level "
                "(default: every trial is a whole demonstration and ends where an activity ends)");
  fit->add_option("--primitive-states", o->primitive_states,
                  "Production states per primitive: N (1 = the seed's form; N > 1 a "
                  "left-to-right sub-chain), or fitted[:N] (per primitive from its labelled "
                  "runs' mean and variance, at most N = 30)")
      ->check(PrimitiveStatesValidator())
      ->capture_default_str();
  fit->add_option("--emission-weight", o->emission_weight,
                  "scaled-posterior: exponent on the scaled likelihoods (< 1 trusts the "
                  "durations and the grammar more)")
      ->check(CLI::Range(1e-9, 1e9))
      ->capture_default_str();
  fit->add_option("--probability-floor", o->probability_floor,
                  "scaled-posterior: posteriors below it are raised to it")
      ->check(CLI::Range(0.0, 0.999999))
      ->capture_default_str();
  fit->add_option("--variance-floor", o->variance_floor, "Smallest Gaussian variance")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  fit->add_option("--transition-pseudo-count", o->transition_pseudo_count,
                  "Added to every allowed transition count")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  fit->add_option("--seed", o->seed, "Seed of the mixtures' k-means++ starts")
      ->capture_default_str();
  fit->add_option("--stream", o->stream, "Stream to train on (default: primary)");
  fit->add_option("-o,--output", o->output, "Model file to write (kind hhmm)")->required();
  fit->add_option("--json", o->json,
                  "Also write the training report (EM trace) as JSON to FILE ('-' = stdout only)");
  fit->callback([&context, o] { RunFit(*o, context); });
}

void AddApply(CLI::App& hhmm, Context& context) {
  auto d = std::make_shared<ApplySettings>();
  CLI::App* decode = hhmm.add_subcommand(
      "decode", "Label each demonstration at both levels (Viterbi over the two-level HHMM)");
  decode->footer(R"(Writes, per demonstration, OUT/<id>.<level>.labels.csv for the model's primitive
level and OUT/<id>.<top-level>.labels.csv for its activity level, in the labels CSV format
of datasets (frames; header start,end,label; end exclusive). The folder is written
atomically: it appears complete or not at all. OUT must not lie inside the input folder.

Examples:
  apprentice hhmm decode kt-np --model hhmm.json --out decoded/
  apprentice hhmm decode seed000 --model m.json --stream kinematics --out runs/labels)");
  decode->add_option("DATASET", d->data, std::string(kDataHelp) + ", CSV folder or CSV file")
      ->required();
  decode->add_option("--model", d->model, "HHMM model file (from 'hhmm fit')")->required();
  decode->add_option("--out", d->out, "Folder for the label files (created if needed)")->required();
  decode->add_option("--stream", d->stream, "Stream to decode (default: primary)");
  decode->callback([&context, d] { RunDecode(*d, context); });

  auto s = std::make_shared<ApplySettings>();
  CLI::App* score =
      hhmm.add_subcommand("score", "Log-likelihood of each demonstration under a two-level HHMM");
  score->footer(R"(Prints, per demonstration, the forward log-likelihood log p(x | model) over both
levels and the value per frame, then the total (the JSON of 'hmm score').

Examples:
  apprentice hhmm score kt-np --model hhmm.json
  apprentice hhmm score kt-np --model hhmm.json --json - | jq .total_log_likelihood)");
  score->add_option("DATASET", s->data, std::string(kDataHelp) + ", CSV folder or CSV file")
      ->required();
  score->add_option("--model", s->model, "HHMM model file (from 'hhmm fit')")->required();
  score->add_option("--stream", s->stream, "Stream to score (default: primary)");
  score->add_option("--json", s->json, "Also write the scores as JSON to FILE ('-' = stdout only)");
  score->callback([&context, s] { RunScore(*s, context); });
}

}  // namespace

void AddHhmmCommands(CLI::App& app, Context& context) {
  CLI::App* hhmm = app.add_subcommand(
      "hhmm", "Two-level hierarchical HMMs over shared primitives (seed 000): fit, decode, score");
  hhmm->footer(R"(Examples:
  apprentice hhmm fit kt-np --level gesture --top-level task -o hhmm.json
  apprentice model check hhmm.json
  apprentice hhmm decode kt-np --model hhmm.json --out decoded/
  apprentice hhmm score kt-np --model hhmm.json
Run 'apprentice hhmm COMMAND --help' for a command's options and examples.)");
  AddFit(*hhmm, context);
  AddApply(*hhmm, context);
}

}  // namespace apprentice::cli
