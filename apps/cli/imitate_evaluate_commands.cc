// SPDX-License-Identifier: Apache-2.0
// `apprentice imitate evaluate`: cross-modal retrieval under a protocol
// (imitation/retrieval_eval.h; docs/imitation.md section 8).

#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/dataset.h"
#include "apprentice/core/error.h"
#include "apprentice/imitation/retrieval_eval.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/signal/resample.h"
#include "context.h"
#include "hmm_options.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

struct EvaluateSettings {
  std::string data, modalities, from, to, protocol = "louo", groups, json;
  std::string label_key = "class", states = "1..20", interpolation = "cubic";
  double pca_variance = 0.8;
  int64_t frames = 100;
  int restarts = 1;
  uint64_t seed = 0;
};

io::Json Number(double v) { return std::isfinite(v) ? io::Json(v) : io::Json(nullptr); }

std::string Cell(double v) { return std::isfinite(v) ? fmt::format("{:.4f}", v) : "-"; }

double Accuracy(const imitation::RetrievalRow& row) {
  const int64_t modelled = row.segments - row.unmodelled;
  return modelled > 0 ? static_cast<double>(row.correct) / static_cast<double>(modelled)
                      : std::nan("");
}

io::Json RowToJson(const imitation::RetrievalEvaluation& r, const imitation::RetrievalRow& row) {
  io::Json methods = io::Json::object();
  for (size_t m = 0; m < imitation::kRetrievalMethods; ++m) {
    io::Json groups = io::Json::object();
    for (size_t k = 0; k < r.groups.size(); ++k) {
      groups[r.groups[k]] = {{"absolute", Number(row.methods[m].absolute[k])},
                             {"start_given", Number(row.methods[m].start_given[k])}};
    }
    methods[std::string(imitation::ToString(static_cast<imitation::RetrievalMethod>(m)))] =
        std::move(groups);
  }
  return {
      {"gesture", row.gesture}, {"segments", row.segments},          {"unmodelled", row.unmodelled},
      {"correct", row.correct}, {"accuracy", Number(Accuracy(row))}, {"rmse", std::move(methods)}};
}

io::Json EvaluationToJson(const imitation::RetrievalEvaluation& r, const EvaluateSettings& s,
                          double seconds) {
  io::Json groups = io::Json::array(), folds = io::Json::array(), gestures = io::Json::array(),
           segments = io::Json::array(), methods = io::Json::array();
  for (size_t k = 0; k < r.groups.size(); ++k) {
    groups.push_back({{"name", r.groups[k]}, {"channels", r.group_channels[k]}});
  }
  for (const auto& f : r.folds) {
    folds.push_back({{"name", f.name},
                     {"train", f.train},
                     {"test", f.test},
                     {"gestures", f.gestures},
                     {"states", f.states}});
  }
  for (const auto& row : r.gestures) gestures.push_back(RowToJson(r, row));
  for (size_t m = 0; m < imitation::kRetrievalMethods; ++m) {
    methods.push_back(std::string(imitation::ToString(static_cast<imitation::RetrievalMethod>(m))));
  }
  for (const auto& seg : r.segments) {
    io::Json absolute = io::Json::object(), start = io::Json::object();
    for (size_t m = 0; m < imitation::kRetrievalMethods; ++m) {
      const std::string name(imitation::ToString(static_cast<imitation::RetrievalMethod>(m)));
      absolute[name] = Number(seg.absolute[m]);
      start[name] = Number(seg.start_given[m]);
    }
    segments.push_back({{"id", seg.id},
                        {"fold", seg.fold},
                        {"truth", seg.truth},
                        {"recognised", seg.recognised},
                        {"modelled", seg.modelled},
                        {"rmse_absolute", std::move(absolute)},
                        {"rmse_start_given", std::move(start)}});
  }
  return {{"format", "apprentice-imitation-retrieval"},
          {"version", 1},
          {"dataset", s.data},
          {"from", r.from},
          {"to", r.to},
          {"protocol", r.protocol},
          {"frames", s.frames},
          {"methods", std::move(methods)},
          {"groups", std::move(groups)},
          {"folds", std::move(folds)},
          {"gestures", std::move(gestures)},
          {"overall", RowToJson(r, r.overall)},
          {"segments", std::move(segments)},
          {"wall_time_s", seconds}};
}

void PrintEvaluation(const imitation::RetrievalEvaluation& r, double seconds) {
  std::vector<const imitation::RetrievalRow*> all;
  for (const auto& row : r.gestures) all.push_back(&row);
  all.push_back(&r.overall);
  fmt::print("recognition of the gesture from {} ({}, {} folds):\n", r.from, r.protocol,
             r.folds.size());
  std::vector<std::vector<std::string>> rows;
  for (const auto* row : all) {
    rows.push_back(
        {row->gesture, fmt::format("{}", row->segments), fmt::format("{}", row->unmodelled),
         fmt::format("{}", row->correct),
         std::isfinite(Accuracy(*row)) ? fmt::format("{:.1f} %", 100 * Accuracy(*row)) : "-"});
  }
  fmt::print("{}", FormatTable({"gesture", "segments", "unmodelled", "correct", "accuracy"}, rows));
  std::vector<std::string> header = {"gesture"};
  for (size_t m = 0; m < imitation::kRetrievalMethods; ++m) {
    header.emplace_back(imitation::ToString(static_cast<imitation::RetrievalMethod>(m)));
  }
  for (size_t k = 0; k < r.groups.size(); ++k) {
    fmt::print(
        "\nRMSE of {} group {} ({} channels), time-normalised; absolute (training start) / "
        "start given:\n",
        r.to, r.groups[k], r.group_channels[k].size());
    rows.clear();
    for (const auto* row : all) {
      std::vector<std::string> cells = {row->gesture};
      for (const auto& m : row->methods) {
        cells.push_back(fmt::format("{} / {}", Cell(m.absolute[k]), Cell(m.start_given[k])));
      }
      rows.push_back(std::move(cells));
    }
    fmt::print("{}", FormatTable(header, rows));
  }
  fmt::print("\nwall time {:.1f} s\n", seconds);
}

void RunEvaluate(const EvaluateSettings& s, Context& context) {
  RefuseInputsAsOutputs({{"--json", s.json}}, InputFiles(s.data));
  const auto [lo, hi] = ParseStateRange(s.states);
  imitation::RetrievalEvalOptions o{
      .from = s.from,
      .to = s.to,
      .protocol = s.protocol,
      .groups = imitation::ParseModalities(s.groups),
      .fit = {.label_key = s.label_key,
              .frames = s.frames,
              .pca_variance = s.pca_variance,
              .min_states = lo,
              .max_states = hi,
              .restarts = s.restarts,
              .seed = s.seed,
              .threads = context.threads,
              .reporter = context.reporter},
  };
  o.reproduce.retrieval.method = signal::ParseInterpolation(s.interpolation);
  o.folds.seed = s.seed;
  o.folds.stratify_by = s.label_key;
  imitation::Validate(o);
  const auto specs = imitation::ParseModalities(s.modalities);
  const auto started = std::chrono::steady_clock::now();
  const Dataset dataset = io::LoadDataset(s.data, {.reporter = context.reporter});
  // Options that do not fit the dataset's channels are usage errors; the
  // data's own problems (a missing label, a constant modality) are exit 3.
  imitation::Validate(o, dataset.streams(), specs);
  MakeFolds(dataset, o.protocol, o.folds);
  const imitation::RetrievalEvaluation r =
      AsModelInput(s.data, [&] { return imitation::EvaluateRetrieval(dataset, specs, o); });
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (s.json != "-") PrintEvaluation(r, seconds);
  if (!s.json.empty()) WriteJsonOutput(s.json, EvaluationToJson(r, s, seconds));
}

}  // namespace

void AddImitateEvaluate(CLI::App& imitate, Context& context) {
  auto s = std::make_shared<EvaluateSettings>();
  CLI::App* evaluate = imitate.add_subcommand(
      "evaluate",
      "Recognise from one modality and retrieve another, per fold of a protocol (RMSE)");
  evaluate->footer(R"(Per fold, one model per gesture is fitted on the training demonstrations
(as 'imitate fit'); each test demonstration's gesture is recognised from --from (the other
modalities marginalised out), --to is retrieved through the recognised gesture's states
(Viterbi path of --from, keypoints, cubic interpolation, PCA back-projection) and compared
with the demonstration's own --to trajectory, both time-normalised to --frames frames.
--to is unobserved, so the retrieved course starts at the mean first --to frame of the
gesture's training demonstrations ("absolute"); "start given" adds the held-out
demonstration's own first frame instead (the error of the course alone). Baselines: the
same retrieval through the true gesture's model, and the training mean --to trajectory
of the true and of the recognised gesture. RMSE pooled over frames and channels, for all
of --to's channels and per --groups group; a test gesture without training
demonstrations in its fold is counted as unmodelled and left out of the RMSE.
docs/imitation.md section 8.

Examples:
  apprentice dataset cut kt --level gesture --out ktg
  apprentice imitate evaluate ktg --modalities master='master_*',slave='slave_*' \
    --from master --to slave --groups position='*_pos_*',gripper='*_gripper_angle'
  apprentice imitate evaluate seed002 --modalities hand='hand_*',joints='joint_*' \
    --from hand --to joints --protocol kfold:4 --json r.json)");
  evaluate->add_option("DATASET", s->data, "Dataset folder (with dataset.json)")->required();
  evaluate
      ->add_option("--modalities", s->modalities,
                   "NAME=GLOB,... as for 'imitate fit' (at least --from and --to)")
      ->required();
  evaluate->add_option("--from", s->from, "The observed modality")->required();
  evaluate->add_option("--to", s->to, "The retrieved modality")->required();
  evaluate->add_option("--protocol", s->protocol, "louo, loso or kfold:K")->capture_default_str();
  evaluate->add_option("--groups", s->groups,
                       "NAME=GLOB,... groups of --to's channels scored separately (besides all)");
  evaluate
      ->add_option("--interpolation", s->interpolation,
                   "Through the keypoints: cubic (seed 002 section 3.4) or linear")
      ->check(CLI::IsMember({"cubic", "linear"}))
      ->capture_default_str();
  evaluate
      ->add_option("--label-key", s->label_key,
                   "Metadata key naming each demonstration's gesture (kfold stratifies by it)")
      ->capture_default_str();
  evaluate->add_option("--frames", s->frames, "Frames after time normalisation")
      ->check(CLI::Range(int64_t{2}, int64_t{100000}))
      ->capture_default_str();
  evaluate
      ->add_option("--pca-variance", s->pca_variance,
                   "PCA per modality keeps the fewest components above this fraction")
      ->check(CLI::Range(1e-9, 1.0))
      ->capture_default_str();
  evaluate->add_option("--states", s->states, "BIC over these state counts: MIN..MAX or N")
      ->capture_default_str();
  evaluate->add_option("--restarts", s->restarts, "Baum-Welch starts per state count")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  evaluate->add_option("--seed", s->seed, "Seed of the restarts and of kfold's shuffle")
      ->capture_default_str();
  evaluate->add_option("--json", s->json,
                       "Also write the results (per gesture, per segment) as JSON to FILE ('-' = "
                       "stdout only)");
  evaluate->callback([&context, s] { RunEvaluate(*s, context); });
}

}  // namespace apprentice::cli
