// SPDX-License-Identifier: Apache-2.0
#include "apprentice/report/imitation_report.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/eval/evaluation_result.h"
#include "apprentice/generate/gmr.h"
#include "apprentice/imitation/reproduce.h"
#include "apprentice/io/json.h"
#include "apprentice/report/svg.h"

namespace apprentice::report {

namespace {

using imitation::GestureModel;
using imitation::ImitationModel;
using imitation::Observation;
using imitation::Subset;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A demonstration of the dataset as the model sees it.
struct Prepared {
  const Demonstration* demo;
  std::string truth;  // "" without the label key
  Observation observation;
};

// What the page draws of one gesture's reproduction, in the channels' unit:
// imitation::Reproduce of its first demonstration in the dataset (seed 002
// section 3.4 through the shared states: Viterbi on the observed modalities,
// keypoints with every modality's state means, PCA back-projection, the
// shift undone, the cubic spline) sampled on the model's normalised frames,
// and imitation::Generate's GMR envelope (seed 004 section III-C, V^T S V).
struct Reproduced {
  std::optional<imitation::Reproduction> reproduction;  // none without a demonstration
  std::vector<double> times;                            // normalised, the model's frames
  std::vector<FrameMatrix> values;                      // per modality (when reproduced)
  imitation::Generation generation;
};

Reproduced ReproduceGesture(const ImitationModel& model, size_t gi,
                            std::span<const Prepared* const> own, Subset observed) {
  Reproduced r;
  r.times = generate::UniformTimes(model.frames);
  r.generation = imitation::Generate(model, gi, model.frames);
  if (own.empty()) return r;
  r.reproduction = imitation::Reproduce(model, *own.front()->demo, gi, observed);
  const imitation::Reproduction& p = *r.reproduction;
  std::vector<double> seconds;
  for (double u : r.times) seconds.push_back(p.start_seconds + u * p.duration_seconds);
  for (size_t m = 0; m < model.modalities.size(); ++m) {
    r.values.push_back(imitation::EvaluateModality(p, m, seconds));
  }
  return r;
}

// A prepared modality in the channels' unit (the shift undone).
FrameMatrix Unshifted(const ImitationModel& model, const Observation& x, size_t m) {
  FrameMatrix out = x.modalities[m];
  if (model.shift_start) out.rowwise() += x.first[m];
  return out;
}

std::string Join(const std::vector<std::string>& parts, std::string_view sep) {
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : std::string(sep)) + p;
  return out;
}

void AddBic(Report& report, const GestureModel& g) {
  Series bic{.name = "BIC"}, ll{.name = "−2 log-likelihood", .dashed = true};
  for (const auto& e : g.selection) {
    bic.x.push_back(e.states);
    bic.y.push_back(e.bic);
    ll.x.push_back(e.states);
    ll.y.push_back(-2 * e.log_likelihood);
  }
  const std::vector<Series> series = {bic, ll};
  const auto states = g.hmm.num_states();
  report.AddFigure(
      LineChart(series, {.title = g.name + ": state selection",
                         .x_title = "states",
                         .y_title = "BIC, −2 log L",
                         .markers = {{.x = static_cast<double>(states),
                                      .label = fmt::format("{} chosen", states)}},
                         .show_points = true}),
      fmt::format("Gesture {}: BIC = −2 log L + n_p log T (seed 002 eq. 1) over the state counts "
                  "tried, and −2 log L alone (its distance to BIC is the penalty); the lowest "
                  "BIC chose {} states.",
                  g.name, g.hmm.num_states()));
}

std::vector<Marker> KeypointMarkers(const generate::Keypoints& k) {
  std::vector<Marker> out;
  for (size_t i = 0; i < k.times.size(); ++i) {
    out.push_back({.x = k.times[i], .label = fmt::format("{}", k.states[i] + 1)});
  }
  return out;
}

// A chart over the normalised time [0, 1] of the model's frames.
std::string TimeChart(std::span<const Series> series, std::string title, std::string y_title,
                      std::vector<Marker> markers) {
  return LineChart(series, {.title = std::move(title),
                            .x_title = "normalised time",
                            .y_title = std::move(y_title),
                            .x_min = 0,
                            .x_max = 1,
                            .markers = std::move(markers)});
}

// Where the keypoints come from, for the captions.
std::string Source(std::span<const Prepared* const> own) {
  return own.empty() ? std::string("no demonstration (the dataset has none of this gesture)")
                     : "demonstration " + own.front()->demo->id;
}

void AddModality(Report& report, const ImitationModel& model, size_t gi, size_t m,
                 std::span<const Prepared* const> own, const Reproduced& r,
                 const ImitationReportOptions& o) {
  const GestureModel& g = model.gestures[gi];
  const imitation::Modality& mod = model.modalities[m];
  const size_t channels = std::min(mod.channels.size(), o.max_channels);
  const size_t demos = std::min(own.size(), o.max_demonstrations);
  const std::vector<Marker> markers =
      r.reproduction ? KeypointMarkers(r.reproduction->keypoints) : std::vector<Marker>{};
  const std::string shown =
      channels < mod.channels.size()
          ? fmt::format(" (the first {} of its {} channels)", channels, mod.channels.size())
          : "";
  const std::string y_title = mod.name + ", the channels' unit";
  if (demos > 0) {
    std::vector<Series> series;
    for (size_t c = 0; c < channels; ++c) {
      // Every demonstration in one series, broken between them by a NaN.
      Series s{.name = mod.channels[c], .colour = c};
      for (size_t d = 0; d < demos; ++d) {
        const FrameMatrix x = Unshifted(model, own[d]->observation, m);
        for (Eigen::Index t = 0; t < x.rows(); ++t) {
          s.x.push_back(static_cast<double>(t) / static_cast<double>(x.rows() - 1));
          s.y.push_back(x(t, static_cast<Eigen::Index>(c)));
        }
        s.x.push_back(kNaN);
        s.y.push_back(kNaN);
      }
      series.push_back(std::move(s));
    }
    report.AddFigure(
        TimeChart(series, fmt::format("{}: {} demonstrations", g.name, mod.name), y_title, markers),
        fmt::format("Gesture {}, modality {}{}: {} of the dataset's {} demonstrations of the "
                    "gesture, time-normalised to {} frames; vertical lines: the Viterbi "
                    "keypoints of {} (state numbers, seed 002 §3.4).",
                    g.name, mod.name, shown, demos, own.size(), model.frames, Source(own)));
  }
  std::vector<Series> series;
  const imitation::GeneratedModality& gen = r.generation.modalities[m];
  for (size_t k = 0; k < channels; ++k) {
    const auto K = static_cast<Eigen::Index>(k);
    Series s{.name = mod.channels[k], .colour = k};
    Series e{.name = mod.channels[k] + " GMR ± 2σ", .dashed = true, .colour = k};
    for (int side : {1, -1}) {  // the upper bound, a break, the lower bound
      for (size_t t = 0; t < r.times.size(); ++t) {
        const auto T = static_cast<Eigen::Index>(t);
        e.x.push_back(r.times[t]);
        e.y.push_back(gen.mean(T, K) + side * 2 * gen.stddev(T, K));
      }
      if (side == 1) {
        e.x.push_back(kNaN);
        e.y.push_back(kNaN);
      }
    }
    if (r.reproduction) {
      for (size_t t = 0; t < r.times.size(); ++t) {
        s.x.push_back(r.times[t]);
        s.y.push_back(r.values[m](static_cast<Eigen::Index>(t), K));
      }
      series.push_back(std::move(s));
    }
    series.push_back(std::move(e));
  }
  const bool cross = (o.observed & (1u << m)) == 0;
  const std::string how =
      r.reproduction ? fmt::format(
                           "the trajectory reproduced {} from the keypoints of {} (solid: the "
                           "cubic spline through the states' means, back-projected through the "
                           "modality's PCA, seed 002 §3.4) and ",
                           cross ? fmt::format("across modalities (observed: {})",
                                               imitation::SubsetName(model, o.observed))
                                 : "from its own observation",
                           Source(own))
                     : "no reproduction (the dataset has no demonstration of the gesture), and ";
  report.AddFigure(
      TimeChart(series, fmt::format("{}: {} reproduced", g.name, mod.name), y_title, markers),
      fmt::format("Gesture {}, modality {}{}: {}the envelope mean ± 2 standard deviations of "
                  "Gaussian mixture regression over time on the gesture's HMM (dashed, seed 004 "
                  "§III-C; the PCA's kept components, the training mean start added).",
                  g.name, mod.name, shown, how));
}

// The ROC curve as a line chart with the chance diagonal and the operating point.
std::string RocChart(const eval::RocCurve& roc, const eval::RocPoint& op, std::string_view title) {
  Series curve{.name = "ROC"}, chance{.name = "chance", .dashed = true, .colour = 7};
  for (const auto& p : roc.points) {
    curve.x.push_back(p.fpr);
    curve.y.push_back(p.tpr);
  }
  chance.x = {0, 1};
  chance.y = {0, 1};
  Series point{.name = fmt::format("operating point ({:.1f}% known accepted, {:.1f}% unknown "
                                   "accepted)",
                                   100 * op.tpr, 100 * op.fpr),
               .x = {op.fpr},
               .y = {op.tpr},
               .colour = 3};
  const std::vector<Series> series = {curve, chance, point};
  return LineChart(series, {.title = std::string(title),
                            .x_title = "false positive rate (unknown accepted)",
                            .y_title = "true positive rate (known accepted)",
                            .x_min = 0,
                            .x_max = 1,
                            .y_min = 0,
                            .y_max = 1,
                            .y_percent = true,
                            .show_points = true});
}

void AddRoc(Report& report, const ImitationModel& model, std::span<const Prepared> prepared,
            const std::vector<imitation::Recognition>& recognitions,
            const ImitationReportOptions& o) {
  report.AddSection("Recognition with rejection");
  std::vector<double> scores;
  std::vector<bool> known;
  std::vector<std::string> unknown_names;
  for (size_t i = 0; i < prepared.size(); ++i) {
    if (prepared[i].truth.empty()) continue;
    const bool k = std::any_of(model.gestures.begin(), model.gestures.end(),
                               [&](const GestureModel& g) { return g.name == prepared[i].truth; });
    if (!k && std::find(unknown_names.begin(), unknown_names.end(), prepared[i].truth) ==
                  unknown_names.end()) {
      unknown_names.push_back(prepared[i].truth);
    }
    scores.push_back(recognitions[i].score);
    known.push_back(k);
  }
  bool any = false;
  const eval::RocCurve roc = eval::ComputeRoc(scores, known);
  if (!roc.points.empty()) {
    any = true;
    const eval::RocPoint op = eval::PointAtThreshold(scores, known, 0.0);
    report.AddParagraph(
        RichText("The dataset has gestures no model knows (")
            .Plain(Join(unknown_names, ", "))
            .Plain(fmt::format("): each labelled demonstration's rejection score (rule {}, "
                               "observed {}; docs/imitation.md §5) against whether its gesture "
                               "is known. ",
                               imitation::ToString(model.rule),
                               imitation::SubsetName(model, o.observed)))
            .Plain("The operating point is the model's own threshold, score 0."));
    report.AddFigure(RocChart(roc, op, "ROC of the dataset's demonstrations"),
                     fmt::format("ROC of {} known and {} unknown demonstrations; AUROC {:.3f}.",
                                 roc.positives, roc.negatives, roc.auroc.value_or(kNaN)));
  }
  if (o.open_set) {
    any = true;
    const OpenSetRoc& e = *o.open_set;
    report.AddParagraph(RichText("From the evaluation result ")
                            .Code(e.file)
                            .Plain(fmt::format(" (method {}, {} classes held out of each fold's "
                                               "training, rule ",
                                               e.method, e.held_out))
                            .Code(e.rule)
                            .Plain(fmt::format("): pooled over the folds; accuracy at the "
                                               "operating point {:.1f}%.",
                                               100 * e.accuracy)));
    report.AddFigure(
        RocChart(e.roc, e.operating_point, "ROC of the open-set evaluation"),
        fmt::format("Open-set ROC of {} known and {} unknown test series; AUROC {}.",
                    e.roc.positives, e.roc.negatives,
                    e.roc.auroc ? fmt::format("{:.3f}", *e.roc.auroc) : std::string("n/a")));
  }
  if (!any) {
    report.AddParagraph(
        RichText("No ROC: every labelled demonstration of the dataset is of a gesture the model "
                 "knows, and no evaluation result was given. ")
            .Plain("Give one with ")
            .Code("--json EVAL.json")
            .Plain(" (from ")
            .Code("apprentice eval DATASET ... --open-set K")
            .Plain(") or a dataset with gestures the model lacks."));
  }
}

void AddCostMatrix(Report& report, const ImitationModel& model, std::span<const Prepared> prepared,
                   const ImitationReportOptions& o) {
  report.AddSection("The cost J_tot");
  const size_t ng = model.gestures.size();
  // Rows: the model's gestures that the dataset has, in the model's order (so
  // that the diagonal is each gesture under its own model), then the others
  // in the order first met ("-" for demonstrations without the label).
  std::vector<std::string> order, others;
  std::map<std::string, std::pair<Eigen::VectorXd, int>> sums;
  for (const Prepared& p : prepared) {
    const std::string truth = p.truth.empty() ? "-" : p.truth;
    auto [it, inserted] =
        sums.try_emplace(truth, Eigen::VectorXd::Zero(static_cast<Eigen::Index>(ng)), 0);
    if (inserted) others.push_back(truth);
    for (size_t g = 0; g < ng; ++g) {
      it->second.first(static_cast<Eigen::Index>(g)) +=
          imitation::ComputeCost(model, p.observation, g, o.observed).j_tot;
    }
    ++it->second.second;
  }
  for (const GestureModel& g : model.gestures) {
    if (sums.contains(g.name)) order.push_back(g.name);
  }
  // Cell (i, i) is gesture i under its own model only when the dataset has them all.
  const bool diagonal = order.size() == ng;
  for (const std::string& name : others) {
    if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
  }
  Eigen::MatrixXd matrix(static_cast<Eigen::Index>(order.size()), static_cast<Eigen::Index>(ng));
  std::vector<std::string> rows, cols;
  for (size_t i = 0; i < order.size(); ++i) {
    const auto& [sum, n] = sums.at(order[i]);
    matrix.row(static_cast<Eigen::Index>(i)) = sum.transpose() / static_cast<double>(n);
    rows.push_back(fmt::format("{} ({})", order[i], n));
  }
  for (const auto& g : model.gestures) cols.push_back(g.name);
  report.AddParagraph(
      RichText("The mean J_tot (seed 002 eqs. 2–6; 0 = a perfect reproduction, 1 = none) of "
               "each gesture's demonstrations (rows, their count in brackets) under each model "
               "(columns), observed ")
          .Plain(imitation::SubsetName(model, o.observed))
          .Plain("; the numbers of ")
          .Code("apprentice imitate cost")
          .Plain(". Rows: the model's gestures first, in its order, so that the diagonal is "
                 "each gesture under its own model, then the gestures it lacks. As in seed 002 "
                 "Fig. 11 each square's side is proportional to J_tot: models that tell the "
                 "gestures apart give small squares on the diagonal and large ones elsewhere."));
  report.AddFigure(HeatMap(matrix, rows, cols,
                           {.title = "J_tot: test gestures x models",
                            .x_title = "model",
                            .y_title = "gesture",
                            .format = CellFormat::kNumber,
                            .decimals = 2,
                            .min = 0,
                            .max = 1,
                            .highlight_diagonal = diagonal,
                            .sized_cells = true}),
                   diagonal ? "J_tot of each gesture's demonstrations (rows) under each model "
                              "(columns); outlined: each gesture under its own model."
                            : "J_tot of each gesture's demonstrations (rows) under each model "
                              "(columns).");
}

// The commands that make such a page from the built-in demonstrator.
void AddCommands(Report& report) {
  report.AddSection("Reproduce");
  report.AddCode(
      "apprentice dataset generate seed002 --out seed002\n"
      "apprentice imitate fit seed002 --modalities hand='hand_*',joints='joint_*' -o m.json\n"
      "apprentice imitate report seed002 --model m.json --from hand --out report.html");
}

void AddSummary(Report& report, const ImitationModel& model, std::span<const Prepared> prepared,
                const std::vector<imitation::Recognition>& recognitions) {
  report.AddSection("Models");
  std::vector<std::string> header = {"gesture", "training demos", "states"};
  for (const auto& m : model.modalities) header.push_back(m.name + " components");
  header.insert(header.end(), {"dataset demos", "recognised", "accepted"});
  Table table(header,
              "Each gesture's model (seed 002 §3.1–3.2: PCA per modality keeping the variance "
              "ratio asked for, states by BIC) and its demonstrations in the dataset: how many "
              "the best model names correctly, and how many of those the rejection rule accepts.");
  for (size_t g = 0; g < model.gestures.size(); ++g) {
    const GestureModel& gm = model.gestures[g];
    std::vector<Cell> row = {Cell::Text(gm.name), Cell::Integer(gm.demonstrations),
                             Cell::Integer(gm.hmm.num_states())};
    for (const auto& p : gm.pca) row.push_back(Cell::Integer(p.num_components()));
    int64_t n = 0, right = 0, accepted = 0;
    for (size_t i = 0; i < prepared.size(); ++i) {
      if (prepared[i].truth != gm.name) continue;
      ++n;
      if (recognitions[i].best == g) {
        ++right;
        accepted += recognitions[i].accepted;
      }
    }
    row.push_back(Cell::Integer(n));
    row.push_back(Cell::Integer(right));
    row.push_back(Cell::Integer(accepted));
    table.AddRow(std::move(row));
  }
  report.AddTable(table);
}

}  // namespace

OpenSetRoc ReadOpenSetRoc(const std::string& path) {
  const io::JsonDocument doc = io::ReadJsonFile(path);
  const io::JsonValue root = doc.root();
  eval::CheckEvaluationHeader(root);
  if (root.At("kind").String() != "classification") {
    root.At("kind").Fail(
        fmt::format("expected \"classification\" (an isolated-recognition result), found {}",
                    root.At("kind").raw().dump()));
  }
  const io::JsonValue overall = root.At("overall");
  const std::optional<io::JsonValue> open_set = overall.Find("open_set");
  if (!open_set) {
    overall.Fail("expected an \"open_set\" member: the result of an eval run with --open-set K");
  }
  OpenSetRoc r;
  r.file = path;
  r.method = root.At("method").String();
  r.rule = overall.At("rejection_threshold_rule").String();
  r.held_out = open_set->At("held_out").Int(0);
  r.accuracy = open_set->At("accuracy").Number();
  r.roc.positives = open_set->At("known").Int(0);
  r.roc.negatives = open_set->At("unknown").Int(0);
  if (auto a = open_set->Find("auroc")) r.roc.auroc = a->Number();
  const auto point = [](const io::JsonValue& v) {
    eval::RocPoint p;
    const auto t = v.Find("threshold");
    p.threshold = t ? t->Number() : std::numeric_limits<double>::infinity();
    p.tpr = v.At("tpr").Number();
    p.fpr = v.At("fpr").Number();
    for (const char* key : {"tpr", "fpr"}) {
      const double x = v.At(key).Number();
      if (!(x >= 0 && x <= 1)) {
        v.At(key).Fail(fmt::format("expected a rate in [0, 1], found {}", x));
      }
    }
    p.true_positives = v.At("true_positives").Int(0);
    p.false_positives = v.At("false_positives").Int(0);
    return p;
  };
  r.operating_point = point(open_set->At("operating_point"));
  const io::JsonValue roc = open_set->At("roc");
  const size_t n = roc.ArraySize();
  for (size_t i = 0; i < n; ++i) {
    r.roc.points.push_back(point(roc.At(i)));
    if (i > 0 && !(r.roc.points[i].threshold < r.roc.points[i - 1].threshold)) {
      roc.At(i).At("threshold").Fail("expected thresholds decreasing along the curve");
    }
  }
  return r;
}

Report ImitationReport(const ImitationModel& model, const Dataset& dataset,
                       const ImitationReportOptions& options, const Provenance& provenance) {
  imitation::Validate(model);
  if (options.max_demonstrations < 1 || options.max_channels < 1) {
    throw InvalidArgument(fmt::format(
        "imitation report: expected max_demonstrations and max_channels >= 1, found {} and {}",
        options.max_demonstrations, options.max_channels));
  }
  ImitationReportOptions o = options;
  const Subset all = imitation::FullSubset(model);
  if (o.observed == 0) o.observed = all;
  if ((o.observed & ~all) != 0) {
    throw InvalidArgument(
        fmt::format("imitation report: subset {} is not one of the model's {} "
                    "modalities",
                    o.observed, model.modalities.size()));
  }

  std::vector<Prepared> prepared;
  for (const Demonstration& d : dataset.demonstrations()) {
    const std::string* label = d.FindMetadata(model.label_key);
    prepared.push_back({&d, label == nullptr ? "" : *label, imitation::Prepare(model, d)});
  }
  std::vector<imitation::Recognition> recognitions;
  for (const Prepared& p : prepared) {
    recognitions.push_back(imitation::Recognize(model, p.observation, o.observed));
  }

  Report report("apprentice — imitation from several modalities (seed 002)");
  report.set_subtitle(
      "Gesture models (PCA per modality, one HMM per gesture chosen by BIC), keypoint "
      "reproduction across modalities, recognition with rejection and the cost J of "
      "Calinon and Billard.");
  std::vector<std::string> modalities;
  for (const auto& m : model.modalities) {
    modalities.push_back(
        fmt::format("{} ({} channels of stream {})", m.name, m.channels.size(), m.stream));
  }
  // No clock and no thread count: the page depends on its inputs only.
  const std::vector<std::pair<std::string, std::string>> metadata = {
      {"command", provenance.command_line.empty() ? "(library call)" : provenance.command_line},
      {"apprentice", fmt::format("{} ({})", provenance.apprentice_version, provenance.git_commit)},
      {"model", o.model_name},
      {"dataset", o.dataset_name.empty() ? dataset.name() : o.dataset_name},
      {"modalities", Join(modalities, ", ")},
      {"observed", imitation::SubsetName(model, o.observed)}};
  for (const auto& [name, value] : metadata) {
    if (!value.empty()) report.AddMetadata(name, value);
  }

  AddSummary(report, model, prepared, recognitions);
  for (size_t g = 0; g < model.gestures.size(); ++g) {
    const GestureModel& gm = model.gestures[g];
    std::vector<const Prepared*> own;
    for (const Prepared& p : prepared) {
      if (p.truth == gm.name) own.push_back(&p);
    }
    report.AddSection("Gesture " + gm.name);
    const Reproduced r = ReproduceGesture(model, g, own, o.observed);
    std::vector<std::string> comps;
    for (size_t m = 0; m < gm.pca.size(); ++m) {
      comps.push_back(fmt::format("{} {}", gm.pca[m].num_components(), model.modalities[m].name));
    }
    report.AddParagraph(fmt::format(
        "{} training demonstrations; PCA keeps {} components; {} states. The dataset has {} "
        "demonstrations of it; the keypoints come from {}, observed through {}.",
        gm.demonstrations, Join(comps, " + "), gm.hmm.num_states(), own.size(), Source(own),
        imitation::SubsetName(model, o.observed)));
    AddBic(report, gm);
    for (size_t m = 0; m < model.modalities.size(); ++m)
      AddModality(report, model, g, m, own, r, o);
  }
  AddRoc(report, model, prepared, recognitions, o);
  AddCostMatrix(report, model, prepared, o);
  AddCommands(report);
  return report;
}

void WriteImitationReport(const std::string& path, const ImitationModel& model,
                          const Dataset& dataset, const ImitationReportOptions& options,
                          const Provenance& provenance) {
  ImitationReport(model, dataset, options, provenance).Write(path);
}

}  // namespace apprentice::report
