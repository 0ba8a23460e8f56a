// SPDX-License-Identifier: Apache-2.0
// `apprentice recognize fit|run`: the seed-001 recogniser (SVM + HMM) fitted
// once and saved, then run on recordings. Option parsing and printing only;
// the model is recognition::SvmHmmRecognizer (svm_hmm_recognizer.h).

#include <omp.h>

#include <memory>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/error.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "apprentice/io/folder_transaction.h"
#include "apprentice/io/labels_csv.h"
#include "apprentice/recognition/svm_hmm_recognizer.h"
#include "context.h"
#include "paths.h"
#include "svm_hmm_flags.h"

namespace apprentice::cli {
namespace {

// The dataset indices of the ids `list` (comma-separated; empty = all).
std::vector<size_t> Select(const Dataset& d, const std::string& option, const std::string& list) {
  std::vector<size_t> out;
  const std::vector<std::string> ids = SplitList(option, "demonstration ids", list);
  if (ids.empty()) {
    for (size_t i = 0; i < d.size(); ++i) out.push_back(i);
    return out;
  }
  const std::set<std::string> wanted(ids.begin(), ids.end());
  std::set<std::string> found;
  for (size_t i = 0; i < d.size(); ++i) {
    if (wanted.contains(d[i].id)) {
      out.push_back(i);
      found.insert(d[i].id);
    }
  }
  for (const std::string& id : ids) {
    if (!found.contains(id)) {
      throw InvalidArgument(fmt::format("{}: expected ids of demonstrations of {}, found {}",
                                        option, QuoteFound(d.name()), QuoteFound(id)));
    }
  }
  return out;
}

void AddFit(CLI::App& group, Context& context) {
  struct Options {
    std::string dataset, out, level = "gesture", train;
    SvmHmmFlags svm;
    uint64_t seed = 0;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = group.add_subcommand(
      "fit", "Fit the seed-001 recogniser (SVM + HMM) on a dataset and save it as a model file");
  cmd->footer(R"(Runs the steps of one 'eval --method svm-hmm' fold on the training demonstrations
(all, or --train): the feature pipeline, the (C, gamma) grid by grouped inner
cross-validation, the final SVM with Platt probabilities, out-of-subject inner SVMs
and the HMM decoder over their outputs (bare: the decoder chosen by inner
cross-validation; --emission, --duration, --decode, --emission-weight or
--transition-pseudo-count fix it, as in eval). A fit on an eval fold's training
demonstrations is that fold's model. Writes a model file of kind svm-hmm-recognizer
(docs/formats.md), read by 'recognize run', 'model check' and 'serve'.

Examples:
  apprentice recognize fit jigsaws-kt -o kt.json
  apprentice recognize fit jigsaws-kt -o kt.json --train B001,B002,C001,C002 --decode posterior
  apprentice recognize fit jigsaws-kt -o kt.json --features slave --context 10,20)");
  cmd->add_option("DATASET", o->dataset, "Dataset folder")->required();
  cmd->add_option("-o,--out", o->out, "Model file to write")->required();
  cmd->add_option("--level", o->level, "Label level to recognise")->capture_default_str();
  cmd->add_option("--train", o->train,
                  "Comma-separated ids of the demonstrations to train on (default: all with "
                  "labels at the level)");
  AddSvmHmmFlags(cmd, o->svm, false);
  cmd->add_option("--seed", o->seed, "Seed of the Platt folds")->capture_default_str();
  cmd->callback([&context, o] {
    RefuseInputsAsOutputs({{"-o", o->out}}, InputFiles(o->dataset));
    const Dataset d = io::LoadDataset(o->dataset, {.reporter = context.reporter});
    recognition::SvmHmmOptions options;
    options.level = o->level;
    options.features = FeatureOptionsOf(o->svm);
    options.subsample = o->svm.subsample;
    if (HasDecoderVariant(o->svm, true)) options.hmm = DecoderVariantOf(o->svm);
    options.seed = o->seed;
    d.vocabulary(o->level);  // A level the dataset lacks: a usage error before any work.
    const recognition::SvmHmmRecognizer r = recognition::FitSvmHmmRecognizer(
        d, Select(d, "--train", o->train), options, context.reporter);
    const int threads = context.threads > 0 ? context.threads : omp_get_max_threads();
    recognition::WriteSvmHmmRecognizer(o->out, r,
                                       CurrentProvenance(context.command_line, o->seed, threads));
    if (context.quiet) return;
    const io::Json& f = r.details();
    fmt::print(
        "wrote {}: {} labels at level {} from {} training demonstrations, {} features, C {} "
        "gamma {:.6g}, {} support vectors, decoder {} (weight {}, transition pseudo-count {})\n",
        o->out, r.labels().size(), r.level(), f.at("train_ids").size(), r.dimension(),
        r.svm().parameters().c, r.svm().parameters().gamma, r.svm().num_support_vectors(),
        recognition::DecodeRuleName(r.hmm().options().decode), r.hmm().options().emission_weight,
        r.hmm().options().transition_pseudo_count);
  });
}

void AddRun(CLI::App& group, Context& context) {
  struct Options {
    std::string dataset, model, out, ids;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = group.add_subcommand(
      "run", "Label every frame of a dataset's demonstrations with a saved recogniser");
  cmd->footer(R"(Writes DIR/<id>.labels.csv per demonstration (start,end,label in frames, end
exclusive: the label files of docs/formats.md section 3), all at once: DIR must be new
or empty. Prints per demonstration its frames, segments and, where it has labels at
the recogniser's level, the frame accuracy.

Examples:
  apprentice recognize run jigsaws-kt --model kt.json --out labels/
  apprentice recognize run jigsaws-kt --model kt.json --out labels/ --ids D001,D002)");
  cmd->add_option("DATASET", o->dataset, "Dataset folder")->required();
  cmd->add_option("--model", o->model, "Recogniser file from 'recognize fit'")->required();
  cmd->add_option("--out", o->out, "New folder for the label files")->required();
  cmd->add_option("--ids", o->ids,
                  "Comma-separated ids of the demonstrations to label (default: all)");
  cmd->callback([&context, o] {
    std::vector<std::string> inputs = InputFiles(o->dataset);
    inputs.push_back(o->model);
    RefuseInputsAsOutputs({{"--out", o->out}}, inputs);
    const recognition::SvmHmmRecognizerFile m = recognition::ReadSvmHmmRecognizer(o->model);
    const recognition::SvmHmmRecognizer& r = m.recognizer;
    if (r.features() == nullptr) {
      throw InvalidArgument(fmt::format(
          "--model {}: expected a recogniser with its feature pipeline, found one fitted on "
          "feature frames (from the Python module)",
          QuoteFound(o->model)));
    }
    const Dataset d = io::LoadDataset(o->dataset, {.reporter = context.reporter});
    const std::vector<size_t> chosen = Select(d, "--ids", o->ids);
    io::FolderTransaction folder = io::FolderTransaction::Begin(
        o->out, {.writer = "recognize run", .content = "label folder"});
    std::vector<std::vector<std::string>> rows;
    for (size_t n = 0; n < chosen.size(); ++n) {
      const Demonstration& demo = d[chosen[n]];
      const LabelTrack labels = r.Recognize(demo).labels;
      const Segments segments = Segments::FromTrack(labels);
      io::WriteFileAtomically(folder.PathOf(demo.id + ".labels.csv"),
                              io::FormatLabelCsv(segments, r.labels()));
      std::string accuracy = "-";
      if (const LabelTrack* truth = demo.FindLabels(r.level())) {
        const LabelVocabulary& v = d.vocabulary(r.level());
        int64_t labelled = 0, right = 0;
        for (int64_t t = 0; t < truth->num_frames() && t < labels.num_frames(); ++t) {
          if ((*truth)[t] == kUnlabelled) continue;
          ++labelled;
          right += v.Name((*truth)[t]) == r.labels().Name(labels[t]) ? 1 : 0;
        }
        if (labelled > 0) {
          accuracy = fmt::format(
              "{:.1f}", 100.0 * static_cast<double>(right) / static_cast<double>(labelled));
        }
      }
      rows.push_back({demo.id, std::to_string(labels.num_frames()), std::to_string(segments.size()),
                      accuracy});
      ProgressTo(context.reporter, "recognize", static_cast<int64_t>(n + 1),
                 static_cast<int64_t>(chosen.size()));
    }
    folder.Commit();
    if (context.quiet) return;
    fmt::print("wrote {}: {} label files (level {})\n{}", o->out, rows.size(), r.level(),
               FormatTable({"demonstration", "frames", "segments", "accuracy %"}, rows));
  });
}

}  // namespace

void AddRecognizeCommands(CLI::App& app, Context& context) {
  CLI::App* group = app.add_subcommand(
      "recognize", "Fit, save and run the seed-001 per-frame recogniser (SVM + HMM)");
  group->footer(R"(Examples:
  apprentice recognize fit jigsaws-kt -o kt.json
  apprentice recognize run jigsaws-kt --model kt.json --out labels/
Run 'apprentice recognize COMMAND --help' for a command's options and examples.)");
  AddFit(*group, context);
  AddRun(*group, context);
}

}  // namespace apprentice::cli
