// SPDX-License-Identifier: Apache-2.0
// `apprentice assist`: seed 004's online learning assistant (docs/assist.md).
// The group; each command lives in its own file and registers itself here.
// `assist learn` and `assist predict` are here (the dataset replay is in
// eval/assist_replay.h, the model file in io/primitive_tree_file.h).

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apprentice/core/error.h"
#include "apprentice/core/provenance.h"
#include "apprentice/eval/assist_replay.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "apprentice/io/folder_transaction.h"
#include "apprentice/io/primitive_tree_file.h"
#include "assist_anchor.h"
#include "context.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

struct LearnArgs {
  std::string dataset;
  std::string out;
  std::vector<std::string> channels;
  std::vector<std::string> recordings;
  double rate = 0;
  double cutoff = assist::TreeOptions{}.cutoff;
  double relative_cutoff = assist::TreeOptions{}.relative_cutoff;
  int states = assist::EncodeOptions{}.states;
  std::string twist = "seed";
  std::string anchor;
  std::string json;
};

struct PredictArgs {
  std::string dataset;
  std::string model;
  std::string out;
  std::string level;
  std::vector<std::string> recordings;
  bool learn = false;
  std::string anchor;
  std::string json;
};

// The indices of `ids` in the dataset, in the order given (empty: all).
std::vector<size_t> Indices(const Dataset& d, const std::vector<std::string>& ids) {
  std::vector<size_t> out;
  for (const auto& id : ids) {
    const auto k = d.Find(id);
    if (!k) throw InvalidArgument(fmt::format("--recordings: no recording {} in the dataset", id));
    out.push_back(*k);
  }
  return out;
}

void AddLearn(CLI::App* assist, Context& context) {
  auto o = std::make_shared<LearnArgs>();
  CLI::App* cmd = assist->add_subcommand(
      "learn", "Learn the primitive tree and graph online over a dataset's recordings in sequence");
  cmd->add_option("DATASET", o->dataset, "Dataset folder (with dataset.json)")->required();
  cmd->add_option("-o,--out", o->out, "Model file to write (kind primitive-tree)")->required();
  cmd->add_option("--channels", o->channels,
                  "Channel name patterns of the primary stream (default: all; seed 004: the 12 "
                  "channels of `dataset import icsc --channels seed004`)");
  // The bound keeps an absurd rate from resampling a recording into billions
  // of frames (bounded memory; the resampler's own limit is 2^31 frames).
  cmd->add_option("--rate", o->rate,
                  "Resample to this rate, Hz, at most 10000 (default 0: keep each recording's)")
      ->check(CLI::Range(0.0, 10000.0));
  cmd->add_option("--recordings", o->recordings,
                  "Recording ids to learn from, in this order (default: all, in dataset order)");
  CLI::Option* cutoff = cmd->add_option("--cutoff", o->cutoff,
                                        "An absolute top-level KL threshold of the tree, nats "
                                        "per frame, > 0, in place of the relative one "
                                        "(TreeOptions::cutoff)")
                            ->check(CLI::PositiveNumber);
  cmd->add_option("--relative-cutoff", o->relative_cutoff,
                  "KL threshold of the tree relative to the median distance among the 16 most "
                  "recent segments there (root, node), in (0, 1) (TreeOptions::relative_cutoff)")
      ->check(CLI::Range(1e-9, 0.999999))
      ->capture_default_str()
      ->excludes(cutoff);
  cmd->add_option("--states", o->states, "States per primitive (seed 004: 15)")
      ->capture_default_str();
  cmd->add_option("--twist", o->twist,
                  "Twist of the velocity factor: seed = pos_* channels differenced and ang_vel_* "
                  "as given (per frame at the first recording's rate); all = every channel "
                  "differenced")
      ->check(CLI::IsMember({"seed", "all"}))
      ->capture_default_str();
  AddAnchorOption(cmd, o->anchor,
                  "Where the predictions stand, kept in the model file: observed = the frame "
                  "plus the model's displacement over the horizon (default), model = seed 004's "
                  "eq. 2 as written, blend = the model's while the frame is within its spread");
  cmd->add_option("--json", o->json, "Write the summary as JSON to this file (- = stdout)");
  cmd->callback([&context, o, cutoff] {
    RefuseInputsAsOutputs({{"--out", o->out}, {"--json", o->json}}, InputFiles(o->dataset));
    const Dataset d = io::LoadDataset(o->dataset, {.reporter = context.reporter});
    const std::vector<std::string> channels = eval::MatchChannels(d, o->channels);
    const std::vector<eval::AssistRecording> recordings =
        eval::AssistRecordings(d, channels, o->rate, "", Indices(d, o->recordings));
    assist::LearnerOptions options;
    options.scale = eval::ChannelScale(recordings);
    options.tree.cutoff = o->cutoff;
    options.tree.relative_cutoff = cutoff->count() > 0 ? 0.0 : o->relative_cutoff;
    options.tree.encode.states = o->states;
    if (o->twist == "seed")
      eval::SetSeedTwist(options.predict, channels, recordings.front().rate_hz);
    if (!o->anchor.empty()) options.predict.anchor = AnchorNamed(o->anchor);
    assist::OnlineLearner learner(options);
    eval::LearnRecordings(learner, recordings);
    const io::PrimitiveTreeModel model = io::PrimitiveTreeModelOf(learner, channels, o->rate);
    io::WritePrimitiveTreeModel(o->out, model,
                                CurrentProvenance(context.command_line, std::nullopt, 1));
    int64_t frames = 0;
    for (const auto& r : recordings) frames += r.frames.rows();
    int64_t top = 0;
    for (const auto& n : model.nodes) top += n.parent < 0 ? 1 : 0;
    const io::Json summary = {{"recordings", recordings.size()},
                              {"frames", frames},
                              {"channels", channels},
                              {"segments", model.segments.size()},
                              {"nodes", model.nodes.size()},
                              {"top_level_nodes", top},
                              {"graph_edges", model.graph.counts().size()},
                              {"model", o->out}};
    if (!context.quiet && o->json != "-") {
      fmt::print(
          "{}: {} recordings, {} frames of {} channels: {} segments, {} nodes ({} top-level), "
          "{} graph edges\n",
          o->out, recordings.size(), frames, channels.size(), model.segments.size(),
          model.nodes.size(), top, model.graph.counts().size());
    }
    if (!o->json.empty()) WriteJsonOutput(o->json, summary);
  });
}

void AddPredict(CLI::App* assist, Context& context) {
  auto o = std::make_shared<PredictArgs>();
  CLI::App* cmd = assist->add_subcommand(
      "predict",
      "Replay a dataset's recordings through a learned primitive tree: per-frame node, state and "
      "prediction at the horizon, and scores against a label level");
  cmd->add_option("DATASET", o->dataset, "Dataset folder (with dataset.json)")->required();
  cmd->add_option("--model", o->model, "Model file of kind primitive-tree (assist learn)")
      ->required();
  cmd->add_option("--out", o->out,
                  "New folder: ID.predict.csv and ID.segments.csv per recording (and "
                  "scores.json with --level)")
      ->required();
  cmd->add_option("--level", o->level,
                  "Label level to score against (frame accuracy after a majority mapping of "
                  "nodes to labels, edit score)");
  cmd->add_option("--recordings", o->recordings, "Recording ids to replay (default: all)");
  cmd->add_flag("--learn", o->learn,
                "Keep learning during the replay (default: the tree and graph stay as in the "
                "model file)");
  AddAnchorOption(cmd, o->anchor,
                  "Where the predictions stand, in place of the model file's (observed, model "
                  "or blend; see assist learn --help)");
  cmd->add_option("--json", o->json,
                  "Write the summary and scores as JSON to this file (- = stdout)");
  cmd->callback([&context, o] {
    std::vector<std::string> inputs = InputFiles(o->dataset);
    inputs.push_back(o->model);
    RefuseInputsAsOutputs({{"--out", o->out, true}, {"--json", o->json}}, inputs);
    io::PrimitiveTreeModelFile file = io::ReadPrimitiveTreeModel(o->model);
    if (!o->anchor.empty()) file.model.options.predict.anchor = AnchorNamed(o->anchor);
    const Dataset d = io::LoadDataset(o->dataset, {.reporter = context.reporter});
    const std::vector<eval::AssistRecording> recordings = eval::AssistRecordings(
        d, file.model.channels, file.model.rate, o->level, Indices(d, o->recordings));
    const auto learner = io::MakeLearner(file.model, o->learn);
    std::vector<eval::ReplayedRecording> replayed;
    for (const auto& r : recordings) replayed.push_back(eval::Replay(*learner, r));

    io::Json summary = {
        {"model", o->model},
        {"learn", o->learn},
        {"anchor", std::string(assist::PredictionAnchorName(file.model.options.predict.anchor))}};
    io::Json per = io::Json::array();
    for (size_t k = 0; k < replayed.size(); ++k) {
      per.push_back({{"id", replayed[k].id},
                     {"frames", recordings[k].frames.rows()},
                     {"segments", replayed[k].segments.size()}});
    }
    summary["recordings"] = std::move(per);
    if (!o->level.empty()) {
      const auto groups = eval::ChannelGroups(file.model.channels);
      const auto horizon = static_cast<int64_t>(std::llround(file.model.options.predict.horizon));
      const eval::AssistScores s =
          eval::ScoreReplays(replayed, recordings, d.vocabulary(o->level), horizon, groups);
      io::Json rmse = io::Json::object(), hold = io::Json::object();
      const auto number = [](double v) { return std::isfinite(v) ? io::Json(v) : io::Json(); };
      for (size_t g = 0; g < groups.size(); ++g) {
        rmse[groups[g].name] = number(s.rmse[g]);
        hold[groups[g].name] = number(s.rmse_hold[g]);
      }
      io::Json mapping = io::Json::array();
      for (const auto& [node, label] : s.mapping) {
        mapping.push_back(
            {{"node", node},
             {"label", label < 0 ? std::string() : d.vocabulary(o->level).Name(label)}});
      }
      summary["scores"] = {{"level", o->level},
                           {"frames", s.frames},
                           {"labelled_frames", s.labelled_frames},
                           {"frame_accuracy", s.frame_accuracy},
                           {"edit_score", s.edit_score},
                           {"true_segments", s.true_segments},
                           {"predicted_segments", s.predicted_segments},
                           {"mapping", std::move(mapping)},
                           {"horizon_frames", horizon},
                           {"predicted_frames", s.predicted_frames},
                           {"rmse", std::move(rmse)},
                           {"rmse_hold", std::move(hold)}};
    }
    io::FolderTransaction folder = io::FolderTransaction::Begin(
        o->out, {.writer = "assist predict", .content = "prediction folder"});
    for (size_t k = 0; k < replayed.size(); ++k) {
      io::WriteFileAtomically(
          folder.PathOf(replayed[k].id + ".predict.csv"),
          eval::FormatReplayCsv(replayed[k], file.model.channels, recordings[k].rate_hz));
      io::WriteFileAtomically(folder.PathOf(replayed[k].id + ".segments.csv"),
                              eval::FormatSegmentsCsv(replayed[k]));
    }
    if (summary.contains("scores")) {
      io::WriteFileAtomically(folder.PathOf("scores.json"), io::DumpJson(summary["scores"]));
    }
    folder.Commit();
    if (!context.quiet && o->json != "-") {
      fmt::print("{}: {} recordings replayed ({})\n", o->out, replayed.size(),
                 o->learn ? "learning" : "not learning");
      if (summary.contains("scores")) {
        const io::Json& s = summary["scores"];
        fmt::print("{}: frame accuracy {:.3f}, edit score {:.3f}, {} predicted frames\n", o->level,
                   s["frame_accuracy"].get<double>(), s["edit_score"].get<double>(),
                   s["predicted_frames"].get<int64_t>());
      }
    }
    if (!o->json.empty()) WriteJsonOutput(o->json, summary);
  });
}

}  // namespace

void AddAssistCommands(CLI::App& app, Context& context) {
  CLI::App* assist = app.add_subcommand(
      "assist", "Online learning assistant (seed 004): learn, predict, simulate, live");
  AddLearn(assist, context);
  AddPredict(assist, context);
  AddAssistSimulate(*assist, context);
  AddAssistLive(*assist, context);
}

}  // namespace apprentice::cli
