// SPDX-License-Identifier: Apache-2.0
// `apprentice imitate fit|recognize|cost|reproduce|generate|report`: seed 002
// over a dataset's modalities (imitation/imitation.h, imitation/reproduce.h;
// docs/imitation.md; the report: report/imitation_report.h, docs/report.md).

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "apprentice/core/dataset.h"
#include "apprentice/core/error.h"
#include "apprentice/core/provenance.h"
#include "apprentice/imitation/imitation.h"
#include "apprentice/imitation/reproduce.h"
#include "apprentice/io/csv.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/io/file.h"
#include "apprentice/io/folder_transaction.h"
#include "apprentice/io/imitation_file.h"
#include "apprentice/io/model_file.h"
#include "apprentice/io/text.h"
#include "apprentice/report/imitation_report.h"
#include "context.h"
#include "hmm_options.h"
#include "paths.h"

namespace apprentice::cli {
namespace {

constexpr const char* kDataHelp = "Dataset folder (with dataset.json)";

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size() && !text.empty()) {
    const size_t comma = text.find(',', start);
    out.push_back(text.substr(start, comma == std::string::npos ? comma : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

// --sigma-min hand=0.01,joints=1.5
std::vector<imitation::ModalityValue> ParseModalityValues(const std::string& option,
                                                          const std::string& text) {
  std::vector<imitation::ModalityValue> out;
  for (const std::string& entry : SplitList(text)) {
    const size_t eq = entry.find('=');
    double value = 0;
    size_t used = 0;
    bool ok = eq != std::string::npos && eq > 0;
    if (ok) {
      try {
        value = std::stod(entry.substr(eq + 1), &used);
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok || used != entry.size() - eq - 1 || !std::isfinite(value) || value < 0) {
      throw InvalidArgument(fmt::format(
          "{} entry '{}': expected MODALITY=VALUE with a finite value >= 0 (e.g. hand=0.01)",
          option, entry));
    }
    out.push_back({entry.substr(0, eq), value});
  }
  return out;
}

Dataset Load(const std::string& path, Context& context) {
  return io::LoadDataset(path, {.reporter = context.reporter});
}

// --- fit -------------------------------------------------------------------------

struct FitSettings {
  std::string data, modalities, states = "1..20", topology = "left-right", output, json;
  std::string label_key = "class", rule = "margin", sigma_min, sigma_max;
  double pca_variance = 0.8, reject_quantile = 0.1, variance_floor = 1e-4;
  int64_t frames = 100;
  bool no_shift = false;
  int restarts = 1;
  uint64_t seed = 0;
};

io::Json FitToJson(const imitation::FitResult& r) {
  io::Json gestures = io::Json::array();
  for (size_t g = 0; g < r.gestures.size(); ++g) {
    const imitation::GestureModel& gm = r.model.gestures[g];
    io::Json components = io::Json::object();
    for (size_t m = 0; m < gm.pca.size(); ++m) {
      components[r.model.modalities[m].name] = {
          {"components", gm.pca[m].num_components()},
          {"explained_variance_ratio", gm.pca[m].explained_variance_ratio.sum()}};
    }
    io::Json rows = io::Json::array();
    for (const auto& row : r.gestures[g].rows) {
      rows.push_back({{"states", row.states},
                      {"log_likelihood", row.log_likelihood},
                      {"parameters", row.parameters},
                      {"bic", row.bic}});
    }
    gestures.push_back({{"name", gm.name},
                        {"demonstrations", gm.demonstrations},
                        {"modalities", std::move(components)},
                        {"states", gm.hmm.num_states()},
                        {"selection", std::move(rows)}});
  }
  io::Json modalities = io::Json::array();
  for (const auto& m : r.model.modalities) {
    modalities.push_back({{"name", m.name},
                          {"stream", m.stream},
                          {"channels", m.channels},
                          {"sigma_min", m.sigma_min},
                          {"sigma_max", m.sigma_max}});
  }
  return {{"format", "apprentice-imitation-fit"},
          {"version", 1},
          {"modalities", std::move(modalities)},
          {"gestures", std::move(gestures)}};
}

void RunFit(const FitSettings& s, Context& context) {
  RefuseInputsAsOutputs({{"-o", s.output}, {"--json", s.json}}, InputFiles(s.data));
  const auto [lo, hi] = ParseStateRange(s.states);
  const TopologyOption topology = ParseTopology(s.topology);
  const auto specs = imitation::ParseModalities(s.modalities);
  imitation::FitOptions o{
      .label_key = s.label_key,
      .frames = s.frames,
      .shift_start = !s.no_shift,
      .pca_variance = s.pca_variance,
      .min_states = lo,
      .max_states = hi,
      .topology = topology.ergodic ? train::Topology::kErgodic : train::Topology::kLeftToRight,
      .max_jump = topology.max_jump,
      .restarts = s.restarts,
      .seed = s.seed,
      .relative_variance_floor = s.variance_floor,
      .rule = imitation::ParseRejectionRule(s.rule),
      .reject_quantile = s.reject_quantile,
      .sigma_min = ParseModalityValues("--sigma-min", s.sigma_min),
      .sigma_max = ParseModalityValues("--sigma-max", s.sigma_max),
      .threads = context.threads,
      .reporter = context.reporter,
  };
  imitation::Validate(o);
  const Dataset dataset = Load(s.data, context);
  // The modalities are the option's (a usage error when they do not fit the
  // dataset's channels); a demonstration without the label is the data's.
  imitation::Validate(o, imitation::ResolveModalities(dataset.streams(), specs));
  for (const Demonstration& d : dataset.demonstrations()) {
    const std::string* label = d.FindMetadata(s.label_key);
    if (label == nullptr || label->empty()) {
      ThrowInputError(
          Location{.file = s.data + "/dataset.json"},
          fmt::format("demonstration {} has no metadata '{}', expected every demonstration to name "
                      "its gesture there (--label-key)",
                      d.id, s.label_key));
    }
  }
  const imitation::FitResult r = AsModelInput(s.data, [&] { return Fit(dataset, specs, o); });
  if (!s.output.empty()) {
    io::WriteImitationModel(s.output, r.model,
                            CurrentProvenance(context.command_line, s.seed, omp_get_max_threads()));
  }
  if (s.json != "-") {
    for (const auto& m : r.model.modalities) {
      // Long modalities (JIGSAWS: 38 channels) by their first and last channels.
      const size_t n = m.channels.size();
      const std::string channels =
          n <= 6 ? fmt::format("{}", fmt::join(m.channels, ", "))
                 : fmt::format("{}, {}, {}, ..., {}", m.channels[0], m.channels[1], m.channels[2],
                               m.channels[n - 1]);
      fmt::print("modality {}: {} channels of stream {} ({}), sigma_min {:.4g}, sigma_max {:.4g}\n",
                 m.name, n, m.stream, channels, m.sigma_min, m.sigma_max);
    }
    for (size_t g = 0; g < r.gestures.size(); ++g) {
      const imitation::GestureModel& gm = r.model.gestures[g];
      std::string components;
      for (size_t m = 0; m < gm.pca.size(); ++m) {
        components += fmt::format("{}{} {} ({:.1f} %)", components.empty() ? "" : ", ",
                                  r.model.modalities[m].name, gm.pca[m].num_components(),
                                  100 * gm.pca[m].explained_variance_ratio.sum());
      }
      fmt::print("\ngesture {}: {} demonstrations; PCA components {}\n", gm.name, gm.demonstrations,
                 components);
      std::vector<std::vector<std::string>> rows;
      for (size_t k = 0; k < r.gestures[g].rows.size(); ++k) {
        const auto& row = r.gestures[g].rows[k];
        rows.push_back({fmt::format("{}", row.states), fmt::format("{:.4f}", row.log_likelihood),
                        fmt::format("{}", row.parameters), fmt::format("{:.4f}", row.bic),
                        k == r.gestures[g].best ? "*" : ""});
      }
      fmt::print("{}",
                 FormatTable({"states", "log-likelihood", "parameters", "BIC", "best"}, rows));
    }
    if (!s.output.empty() && !context.quiet) {
      fmt::print("\nwrote {}: {} gestures over {} modalities, {} frames\n", s.output,
                 r.model.gestures.size(), r.model.modalities.size(), r.model.frames);
    }
  }
  if (!s.json.empty()) WriteJsonOutput(s.json, FitToJson(r));
}

// --- recognize and cost ------------------------------------------------------------

struct ApplySettings {
  std::string data, model, from, json;
  bool reject = false;
};

struct Applied {
  io::ImitationModelFile file;
  Dataset dataset;
  imitation::Subset subset = 0;
};

Applied Open(const ApplySettings& s, Context& context) {
  RefuseInputsAsOutputs({{"--json", s.json}}, [&] {
    std::vector<std::string> inputs = InputFiles(s.data);
    inputs.push_back(s.model);
    return inputs;
  }());
  Applied a{io::ReadImitationModel(s.model), {}, 0};
  a.subset = imitation::SubsetOf(a.file.model, SplitList(s.from));
  a.dataset = Load(s.data, context);
  return a;
}

std::string Truth(const imitation::ImitationModel& model, const Demonstration& d) {
  const std::string* label = d.FindMetadata(model.label_key);
  return label == nullptr ? "" : *label;
}

void RunRecognize(const ApplySettings& s, Context& context) {
  const Applied a = Open(s, context);
  const imitation::ImitationModel& model = a.file.model;
  std::vector<std::vector<std::string>> rows;
  io::Json items = io::Json::array();
  int64_t with_truth = 0, correct = 0, unknown = 0;
  for (const Demonstration& d : a.dataset.demonstrations()) {
    const imitation::Recognition r =
        AsModelInput(s.data, [&] { return imitation::Recognize(model, d, a.subset); });
    const std::string truth = Truth(model, d);
    const std::string best = model.gestures[r.best].name;
    const std::string answer = s.reject && !r.accepted ? "unknown" : best;
    unknown += answer == "unknown";
    if (!truth.empty()) {
      ++with_truth;
      // A gesture no model knows is answered right by "unknown".
      const bool known = std::any_of(model.gestures.begin(), model.gestures.end(),
                                     [&](const auto& g) { return g.name == truth; });
      correct += answer == truth || (!known && answer == "unknown");
    }
    std::vector<std::string> row = {d.id, truth.empty() ? "-" : truth, answer,
                                    fmt::format("{:.4f}", r.score)};
    io::Json ll = io::Json::object(), pf = io::Json::object();
    for (size_t g = 0; g < model.gestures.size(); ++g) {
      row.push_back(fmt::format("{:.4f}", r.per_frame[g]));
      ll[model.gestures[g].name] = r.log_likelihoods[g];
      pf[model.gestures[g].name] = r.per_frame[g];
    }
    rows.push_back(std::move(row));
    items.push_back({{"id", d.id},
                     {"truth", truth.empty() ? io::Json(nullptr) : io::Json(truth)},
                     {"best", best},
                     {"answer", answer},
                     {"accepted", r.accepted},
                     {"score", r.score},
                     {"margin", std::isfinite(r.margin) ? io::Json(r.margin) : io::Json(nullptr)},
                     {"log_likelihoods", std::move(ll)},
                     {"per_frame", std::move(pf)}});
  }
  const double accuracy =
      with_truth > 0 ? static_cast<double>(correct) / static_cast<double>(with_truth) : 0.0;
  if (s.json != "-") {
    std::vector<std::string> header = {"demonstration", "truth", "answer", "score"};
    for (const auto& g : model.gestures) header.push_back(g.name);
    fmt::print("observed modalities: {}; per-frame log-likelihood under each model; rule {}{}\n",
               imitation::SubsetName(model, a.subset), imitation::ToString(model.rule),
               s.reject ? " (rejection on: score < 0 answers unknown)" : "");
    fmt::print("{}", FormatTable(header, rows));
    if (with_truth > 0) {
      fmt::print("accuracy: {} of {} ({:.1f} %){}\n", correct, with_truth, 100 * accuracy,
                 s.reject ? fmt::format(", {} unknown", unknown) : "");
    }
  }
  if (!s.json.empty()) {
    io::Json out = {{"format", "apprentice-imitation-recognition"},
                    {"version", 1},
                    {"model", s.model},
                    {"observed", imitation::SubsetName(model, a.subset)},
                    {"rule", std::string(imitation::ToString(model.rule))},
                    {"reject", s.reject},
                    {"demonstrations", std::move(items)},
                    {"with_truth", with_truth},
                    {"correct", correct}};
    out["accuracy"] = with_truth > 0 ? io::Json(accuracy) : io::Json(nullptr);
    WriteJsonOutput(s.json, out);
  }
}

void RunCost(const ApplySettings& s, Context& context) {
  const Applied a = Open(s, context);
  const imitation::ImitationModel& model = a.file.model;
  const size_t ng = model.gestures.size();
  // Rows: the true gestures in the order first met ("-" without the label).
  std::vector<std::string> order;
  std::map<std::string, std::vector<std::vector<double>>> by_truth;  // truth -> demos x models
  io::Json items = io::Json::array();
  for (const Demonstration& d : a.dataset.demonstrations()) {
    std::string truth = Truth(model, d);
    if (truth.empty()) truth = "-";
    const imitation::Observation x =
        AsModelInput(s.data, [&] { return imitation::Prepare(model, d); });
    std::vector<double> j_tot;
    io::Json per_model = io::Json::object();
    for (size_t g = 0; g < ng; ++g) {
      const imitation::Cost c = imitation::ComputeCost(model, x, g, a.subset);
      j_tot.push_back(c.j_tot);
      io::Json modalities = io::Json::object();
      size_t k = 0;
      for (size_t m = 0; m < model.modalities.size(); ++m) {
        if (a.subset & (1u << m)) modalities[model.modalities[m].name] = c.modality_j_tot[k++];
      }
      per_model[model.gestures[g].name] = {{"j_tot", c.j_tot},
                                           {"j_tot_rescaled", c.j_tot_rescaled},
                                           {"modalities", std::move(modalities)},
                                           {"e", c.e},
                                           {"j", c.j},
                                           {"w", c.w},
                                           {"e_rescaled", c.e_rescaled}};
    }
    if (!by_truth.contains(truth)) order.push_back(truth);
    by_truth[truth].push_back(j_tot);
    items.push_back({{"id", d.id},
                     {"truth", truth == "-" ? io::Json(nullptr) : io::Json(truth)},
                     {"models", std::move(per_model)}});
  }
  io::Json matrix = io::Json::array();
  std::vector<std::vector<std::string>> rows;
  for (const std::string& truth : order) {
    const auto& list = by_truth[truth];
    std::vector<double> mean(ng, 0.0);
    for (const auto& v : list) {
      for (size_t g = 0; g < ng; ++g) mean[g] += v[g] / static_cast<double>(list.size());
    }
    std::vector<std::string> row = {truth, fmt::format("{}", list.size())};
    for (double v : mean) row.push_back(fmt::format("{:.4f}", v));
    rows.push_back(std::move(row));
    matrix.push_back({{"truth", truth}, {"demonstrations", list.size()}, {"j_tot", mean}});
  }
  if (s.json != "-") {
    std::vector<std::string> header = {"gesture", "demos"};
    for (const auto& g : model.gestures) header.push_back(g.name);
    fmt::print(
        "J_tot (seed 002 eq. 5; 0 = a perfect reproduction) of the demonstrations of each "
        "gesture (rows, mean) under each model (columns), observed: {}\n",
        imitation::SubsetName(model, a.subset));
    fmt::print("{}", FormatTable(header, rows));
  }
  if (!s.json.empty()) {
    io::Json names = io::Json::array();
    for (const auto& g : model.gestures) names.push_back(g.name);
    WriteJsonOutput(s.json, {{"format", "apprentice-imitation-cost"},
                             {"version", 1},
                             {"model", s.model},
                             {"observed", imitation::SubsetName(model, a.subset)},
                             {"models", std::move(names)},
                             {"matrix", std::move(matrix)},
                             {"demonstrations", std::move(items)}});
  }
}

void AddFit(CLI::App& imitate, Context& context) {
  auto o = std::make_shared<FitSettings>();
  CLI::App* fit = imitate.add_subcommand(
      "fit", "One PCA + HMM model per gesture over named modalities (seed 002)");
  fit->footer(R"(Per demonstration, each modality is time-normalised to --frames frames (which
synchronises modalities recorded at different rates) and shifted so that its first frame is 0;
per gesture a PCA of each modality keeps the fewest components explaining more than
--pca-variance; one HMM with diagonal Gaussian states over all the modalities' scores is
chosen by BIC over --states. Rejection thresholds are learned per gesture by leave-one-out
(docs/imitation.md section 5). Prints, per gesture, the components kept and the BIC table.

Examples:
  apprentice imitate fit seed002 --modalities hand='hand_*',joints='joint_*' -o m.json
  apprentice imitate fit kt --modalities master='master_*',slave='slave_*' --label-key gesture -o m.json
  apprentice imitate fit d/ --states 1..8 --frames 50 --restarts 3 --seed 7 -o m.json --json fit.json
  apprentice imitate fit d/ --modalities hand='hand_*' --sigma-min hand=0.01 -o m.json)");
  fit->add_option("DATASET", o->data, kDataHelp)->required();
  fit->add_option("--modalities", o->modalities,
                  "NAME=GLOB,... over the channel names of all streams (alternatives joined by "
                  "'|'; each modality's channels from one stream; default: one modality of all "
                  "primary-stream channels)");
  fit->add_option("--label-key", o->label_key, "Metadata key naming each demonstration's gesture")
      ->capture_default_str();
  fit->add_option("--frames", o->frames, "Frames after time normalisation (every modality)")
      ->check(CLI::Range(int64_t{2}, int64_t{100000}))
      ->capture_default_str();
  fit->add_flag("--no-shift", o->no_shift,
                "Keep the demonstrations where they are (default: subtract each one's first "
                "frame per modality)");
  fit->add_option("--pca-variance", o->pca_variance,
                  "Keep the fewest PCA components explaining more than this fraction")
      ->check(CLI::Range(1e-9, 1.0))
      ->capture_default_str();
  fit->add_option("--states", o->states, "State counts for BIC: MIN..MAX or N")
      ->capture_default_str();
  fit->add_option("--topology", o->topology, "ergodic, left-right or left-right:MAXJUMP")
      ->capture_default_str();
  fit->add_option("--restarts", o->restarts, "Baum-Welch starts per state count (best kept)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  fit->add_option("--seed", o->seed, "Seed of the restarts' starts")->capture_default_str();
  fit->add_option("--variance-floor", o->variance_floor,
                  "Smallest state variance, relative to the modalities' mean PCA variance")
      ->check(CLI::Range(1e-12, 0.999999))
      ->capture_default_str();
  fit->add_option("--rule", o->rule,
                  "Rejection rule: margin (likelihood and margin over the second model) or "
                  "likelihood")
      ->capture_default_str();
  fit->add_option("--reject-quantile", o->reject_quantile,
                  "Thresholds at this quantile of the leave-one-out values")
      ->check(CLI::Range(0.0, 0.999999))
      ->capture_default_str();
  fit->add_option("--sigma-min", o->sigma_min,
                  "NAME=VALUE,...: f(sigma) = 1 below (sensor accuracy; default 0.05 sigma_max)");
  fit->add_option("--sigma-max", o->sigma_max,
                  "NAME=VALUE,...: f(sigma) = 0 above (default: the modality's largest channel "
                  "standard deviation over all training frames)");
  fit->add_option("-o,--output", o->output, "Model file to write (kind imitation)")->required();
  fit->add_option("--json", o->json,
                  "Also write the fit report (components, BIC tables) as JSON to FILE ('-' = "
                  "stdout only)");
  fit->callback([&context, o] { RunFit(*o, context); });
}

void AddApply(CLI::App& imitate, Context& context) {
  auto r = std::make_shared<ApplySettings>();
  CLI::App* recognize = imitate.add_subcommand(
      "recognize", "Recognise each demonstration by forward likelihood, with rejection");
  recognize->footer(R"(Prints, per demonstration, its true gesture (the model's label key, when the
demonstration has it), the answer, the rejection score (>= 0 = accepted) and the per-frame
log-likelihood under every gesture model, then the accuracy. --from observes only some
modalities (the others are marginalised out, as seed 002 section 4 recognises from the hand
path only). With --reject a score below 0 answers "unknown", which is right for a gesture
no model knows.

Examples:
  apprentice imitate recognize test/ --model m.json
  apprentice imitate recognize test/ --model m.json --from hand --reject
  apprentice imitate recognize test/ --model m.json --json - | jq .accuracy)");
  recognize->add_option("DATASET", r->data, kDataHelp)->required();
  recognize->add_option("--model", r->model, "Model file (from 'imitate fit')")->required();
  recognize->add_option("--from", r->from,
                        "Observed modalities, separated by ',' (default: all of the model's)");
  recognize->add_flag("--reject", r->reject, "Answer \"unknown\" below the learned thresholds");
  recognize->add_option("--json", r->json,
                        "Also write the results as JSON to FILE ('-' = stdout only)");
  recognize->callback([&context, r] { RunRecognize(*r, context); });

  auto c = std::make_shared<ApplySettings>();
  CLI::App* cost = imitate.add_subcommand(
      "cost", "The cost J_tot (seed 002 eqs. 2-6) of each demonstration under every model");
  cost->footer(R"(J = 1 - f(e) per PCA dimension, e the mean distance to the Viterbi path's state
means (eq. 3), weighted by w = f(mean standard deviation along the path) (eq. 6), averaged
over the dimensions (eq. 5). Prints the matrix of the mean J_tot of each true gesture's
demonstrations (rows) under each model (columns), as seed 002 Fig. 11; the JSON holds every
demonstration with J_tot per modality, e, J, w and e' (eq. 4) per dimension.

Examples:
  apprentice imitate cost test/ --model m.json
  apprentice imitate cost test/ --model m.json --from hand --json cost.json)");
  cost->add_option("DATASET", c->data, kDataHelp)->required();
  cost->add_option("--model", c->model, "Model file (from 'imitate fit')")->required();
  cost->add_option("--from", c->from,
                   "Observed modalities, separated by ',' (default: all of the model's)");
  cost->add_option("--json", c->json, "Also write the costs as JSON to FILE ('-' = stdout only)");
  cost->callback([&context, c] { RunCost(*c, context); });
}

// --- reproduce and generate ----------------------------------------------------------

struct ReproduceSettings {
  std::string data, model, from, out, gesture, arm, json;
  bool force = false;
};

// --arm upper=0.30,forearm=0.28,elbow=0:120 (m; limits LO:HI in degrees);
// an entry "default" stands for kinematics::ArmParameters' defaults, which the
// other entries change.
kinematics::ArmParameters ParseArm(const std::string& text) {
  kinematics::ArmParameters arm;
  const auto names = kinematics::JointNames();
  for (const std::string& entry : SplitList(text)) {
    if (entry == "default") continue;  // the defaults, changed by the other entries
    const size_t eq = entry.find('=');
    const std::string key = eq == std::string::npos ? entry : entry.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : entry.substr(eq + 1);
    const auto number = [&](const std::string& v) {
      const io::ParsedDouble x = io::ParseDouble(v);
      if (x.ec != std::errc() || !x.whole || !std::isfinite(x.value)) {
        throw InvalidArgument(fmt::format("--arm entry '{}': '{}' is not a number", entry, v));
      }
      return x.value;
    };
    if (key == "upper") {
      arm.upper_arm_m = number(value);
      continue;
    }
    if (key == "forearm") {
      arm.forearm_m = number(value);
      continue;
    }
    const auto joint = std::find(names.begin(), names.end(), key);
    const size_t colon = value.find(':');
    if (joint == names.end() || colon == std::string::npos) {
      throw InvalidArgument(fmt::format(
          "--arm entry '{}': expected upper=M, forearm=M or JOINT=LO:HI in degrees with JOINT "
          "one of {} (or --arm default)",
          entry, fmt::join(names, ", ")));
    }
    const auto j = static_cast<Eigen::Index>(joint - names.begin());
    arm.lower_rad(j) = kinematics::Radians(number(value.substr(0, colon)));
    arm.upper_rad(j) = kinematics::Radians(number(value.substr(colon + 1)));
  }
  try {
    arm.Validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(fmt::format("--arm {}: {}", text, e.what()));
  }
  return arm;
}

// A file name from a demonstration id: ids are unique in a dataset but may
// hold characters a file name should not.
std::string FileStem(const std::string& id) {
  std::string out = id;
  for (char& c : out) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '-' || c == '_' || c == '.';
    if (!plain) c = '_';
  }
  return out;
}

// The keypoints as a series: time (s), then frame, state and every
// modality's channels (back-projected, the shift undone).
TimeSeries KeypointSeries(const imitation::ImitationModel& model,
                          const imitation::Reproduction& r) {
  const auto k = static_cast<Eigen::Index>(r.keypoints.states.size());
  Eigen::Index width = 2;
  for (const auto& m : r.modalities) width += m.keypoints.cols();
  FrameMatrix values(k, width);
  std::vector<Channel> channels = {{"frame", ""}, {"state", ""}};
  for (Eigen::Index i = 0; i < k; ++i) {
    values(i, 0) = r.keypoints.frames[static_cast<size_t>(i)];
    values(i, 1) = r.keypoints.states[static_cast<size_t>(i)];
  }
  Eigen::Index at = 2;
  for (size_t m = 0; m < r.modalities.size(); ++m) {
    values.middleCols(at, r.modalities[m].keypoints.cols()) = r.modalities[m].keypoints;
    at += r.modalities[m].keypoints.cols();
    for (const auto& c : model.modalities[m].channels) channels.push_back({c, ""});
  }
  return TimeSeries::WithTimestamps(std::move(values), std::move(channels), r.keypoint_seconds);
}

std::vector<Channel> ChannelsOf(const imitation::Modality& m) {
  std::vector<Channel> out;
  for (const auto& c : m.channels) out.push_back({c, ""});
  return out;
}

void RunReproduce(const ReproduceSettings& s, Context& context) {
  RefuseInputsAsOutputs({{"--out", s.out, true}, {"--json", s.json}}, [&] {
    std::vector<std::string> inputs = InputFiles(s.data);
    inputs.push_back(s.model);
    return inputs;
  }());
  const std::optional<kinematics::ArmParameters> arm =
      s.arm.empty() ? std::nullopt : std::optional(ParseArm(s.arm));
  const io::ImitationModelFile file = io::ReadImitationModel(s.model);
  const imitation::ImitationModel& model = file.model;
  const imitation::Subset subset = imitation::SubsetOf(model, SplitList(s.from));
  std::optional<size_t> given;
  if (!s.gesture.empty()) {
    for (size_t g = 0; g < model.gestures.size(); ++g) {
      if (model.gestures[g].name == s.gesture) given = g;
    }
    if (!given) {
      std::vector<std::string> names;
      for (const auto& g : model.gestures) names.push_back(g.name);
      throw InvalidArgument(fmt::format("--gesture {}: the model has no such gesture (it has {})",
                                        s.gesture, fmt::join(names, ", ")));
    }
  }
  const Dataset dataset = Load(s.data, context);
  std::optional<imitation::ArmModalities> arm_modalities;
  if (arm) {
    arm_modalities = AsModelInput(
        s.data, [&] { return imitation::FindArmModalities(model, dataset.streams()); });
  }
  io::FolderTransaction folder = io::FolderTransaction::Begin(
      s.out, {.existing = s.force ? io::ExistingFolder::kReplace : io::ExistingFolder::kRefuse,
              .writer = "imitate reproduce",
              .content = "reproduction"});
  io::Json items = io::Json::array();
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < dataset.size(); ++i) {
    const Demonstration& d = dataset[i];
    const std::string stem = FileStem(d.id);
    const imitation::Recognition rec = AsModelInput(s.data, [&] {
      return imitation::Recognize(model, imitation::Prepare(model, d, subset), subset);
    });
    const size_t g = given ? *given : rec.best;
    const imitation::Reproduction r =
        AsModelInput(s.data, [&] { return imitation::Reproduce(model, d, g, subset); });
    const Demonstration reproduced = imitation::AsDemonstration(model, r, d);
    const imitation::Cost cost = AsModelInput(s.data, [&] {
      return imitation::ComputeCost(model, reproduced, g, imitation::FullSubset(model));
    });
    io::Json files = io::Json::object();
    files["keypoints"] = stem + ".keypoints.csv";
    io::WriteTimeSeriesCsv(folder.PathOf(stem + ".keypoints.csv"), KeypointSeries(model, r));
    for (size_t m = 0; m < model.modalities.size(); ++m) {
      const std::string name = stem + "." + model.modalities[m].name + ".csv";
      files[model.modalities[m].name] = name;
      io::WriteTimeSeriesCsv(
          folder.PathOf(name),
          TimeSeries::WithTimestamps(r.modalities[m].values, ChannelsOf(model.modalities[m]),
                                     r.modalities[m].times));
    }
    const std::string truth = Truth(model, d);
    io::Json item = {{"id", d.id},
                     {"truth", truth.empty() ? io::Json(nullptr) : io::Json(truth)},
                     {"gesture", model.gestures[g].name},
                     {"given", given.has_value()},
                     {"recognised", model.gestures[rec.best].name},
                     {"accepted", rec.accepted},
                     {"keypoints", r.keypoints.states.size()},
                     {"j_tot", cost.j_tot},
                     {"files", std::move(files)}};
    std::vector<std::string> row = {d.id, truth.empty() ? "-" : truth, model.gestures[g].name,
                                    fmt::format("{}", r.keypoints.states.size()),
                                    fmt::format("{:.4f}", cost.j_tot)};
    if (arm) {
      const imitation::ArmReproduction a = AsModelInput(s.data, [&] {
        return imitation::ReproduceArm(model, r, d, *arm_modalities, {.arm = *arm});
      });
      const imitation::Modality& hand = model.modalities[arm_modalities->hand];
      const imitation::Modality& joints = model.modalities[arm_modalities->joints];
      FrameMatrix both(a.joints.rows(), a.joints.cols() + a.hand.cols());
      both << a.joints, a.hand;
      std::vector<Channel> channels = ChannelsOf(joints);
      for (const Channel& c : ChannelsOf(hand)) channels.push_back(c);
      const std::string name = stem + ".arm.csv";
      io::WriteTimeSeriesCsv(
          folder.PathOf(name),
          TimeSeries::WithTimestamps(std::move(both), std::move(channels), a.times));
      item["files"]["arm"] = name;
      item["arm"] = {{"j_tot", a.cost.j_tot},
                     {"w_hand", a.w_hand},
                     {"w_joints", a.w_joints},
                     {"weight_hand_per_m2", a.weights.hand},
                     {"weight_joints_per_rad2", a.weights.joints},
                     {"not_converged", a.not_converged},
                     {"max_hand_residual_m", a.max_hand_residual_m}};
      row.push_back(fmt::format("{:.4f}", a.cost.j_tot));
      row.push_back(fmt::format("{:.2f}/{:.2f}", a.w_hand, a.w_joints));
    }
    items.push_back(std::move(item));
    rows.push_back(std::move(row));
    ProgressTo(context.reporter, "imitate reproduce", static_cast<int64_t>(i + 1),
               static_cast<int64_t>(dataset.size()));
  }
  io::Json index = {{"format", "apprentice-imitation-reproduction"},
                    {"version", 1},
                    {"model", s.model},
                    {"dataset", s.data},
                    {"observed", imitation::SubsetName(model, subset)},
                    {"gesture", given ? io::Json(s.gesture) : io::Json(nullptr)},
                    {"demonstrations", std::move(items)}};
  if (arm) {
    index["arm"] = {{"upper_arm_m", arm->upper_arm_m},
                    {"forearm_m", arm->forearm_m},
                    {"hand", model.modalities[arm_modalities->hand].name},
                    {"joints", model.modalities[arm_modalities->joints].name}};
  }
  io::WriteJsonFile(folder.PathOf("index.json"), index);
  folder.Commit();
  if (s.json != "-") {
    std::vector<std::string> header = {"demonstration", "truth", "gesture", "keypoints", "J_tot"};
    if (arm) {
      header.push_back("arm J_tot");
      header.push_back("w_x/w_theta");
    }
    fmt::print("observed modalities: {}; J_tot of the reproduced trajectories (every modality)\n",
               imitation::SubsetName(model, subset));
    fmt::print("{}", FormatTable(header, rows));
    if (!context.quiet) {
      fmt::print("wrote {}: {} demonstrations reproduced\n", s.out, dataset.size());
    }
  }
  if (!s.json.empty()) WriteJsonOutput(s.json, index);
}

struct GenerateSettings {
  std::string model, gesture, out;
  int64_t frames = 0;
  bool force = false;
};

void RunGenerate(const GenerateSettings& s, Context& context) {
  RefuseInputsAsOutputs({{"--out", s.out, true}}, {s.model});
  const io::ImitationModelFile file = io::ReadImitationModel(s.model);
  const imitation::ImitationModel& model = file.model;
  std::vector<size_t> chosen;
  for (size_t g = 0; g < model.gestures.size(); ++g) {
    if (s.gesture.empty() || model.gestures[g].name == s.gesture) chosen.push_back(g);
  }
  if (chosen.empty()) {
    std::vector<std::string> names;
    for (const auto& g : model.gestures) names.push_back(g.name);
    throw InvalidArgument(fmt::format("--gesture {}: the model has no such gesture (it has {})",
                                      s.gesture, fmt::join(names, ", ")));
  }
  const Eigen::Index frames = s.frames > 0 ? s.frames : model.frames;
  io::FolderTransaction folder = io::FolderTransaction::Begin(
      s.out, {.existing = s.force ? io::ExistingFolder::kReplace : io::ExistingFolder::kRefuse,
              .writer = "imitate generate",
              .content = "generation"});
  io::Json gestures = io::Json::array();
  for (size_t g : chosen) {
    const imitation::Generation gen = imitation::Generate(model, g, frames);
    io::Json files = io::Json::object();
    for (size_t m = 0; m < model.modalities.size(); ++m) {
      const imitation::GeneratedModality& x = gen.modalities[m];
      const Eigen::Index c = x.mean.cols();
      FrameMatrix values(frames, 2 * c);
      std::vector<Channel> channels;
      for (Eigen::Index k = 0; k < c; ++k) {
        values.col(2 * k) = x.mean.col(k);
        values.col(2 * k + 1) = x.stddev.col(k);
        const std::string& name = model.modalities[m].channels[static_cast<size_t>(k)];
        channels.push_back({name, ""});
        channels.push_back({name + "_std", ""});
      }
      const std::string name =
          FileStem(model.gestures[g].name) + "." + model.modalities[m].name + ".csv";
      io::WriteTimeSeriesCsv(
          folder.PathOf(name),
          TimeSeries::WithTimestamps(std::move(values), std::move(channels), gen.times));
      files[model.modalities[m].name] = name;
    }
    gestures.push_back({{"name", model.gestures[g].name}, {"files", std::move(files)}});
  }
  io::WriteJsonFile(folder.PathOf("index.json"), {{"format", "apprentice-imitation-generation"},
                                                  {"version", 1},
                                                  {"model", s.model},
                                                  {"frames", frames},
                                                  {"time", "normalised"},
                                                  {"gestures", std::move(gestures)}});
  folder.Commit();
  if (!context.quiet) {
    fmt::print("wrote {}: {} gesture(s), {} frames per modality (GMR mean and std)\n", s.out,
               chosen.size(), frames);
  }
}

void AddReproduce(CLI::App& imitate, Context& context) {
  auto r = std::make_shared<ReproduceSettings>();
  CLI::App* reproduce = imitate.add_subcommand(
      "reproduce", "Reproduce every modality of each demonstration from the observed ones");
  reproduce->footer(
      R"(Per demonstration: recognised from the --from modalities (or --gesture), Viterbi on that
gesture's HMM marginalised to them, keypoints at (t1 + t2)/2 of each stay carrying the states'
means of every modality (the unobserved ones through the shared states), PCA back-projection,
the shift undone (the observed first frame, or the gesture's training mean start for an
unobserved modality) and a cubic spline at each modality's own stream times (seed 002
section 3.4; docs/imitation.md section 8). Writes into --out (atomically): index.json, and
per demonstration ID.keypoints.csv, ID.MODALITY.csv (the dataset's channel names, a time
column in seconds) and with --arm ID.arm.csv: the joints and hand of the 4-DOF arm by
inverse kinematics minimising w_x |FK - x'|^2 + w_theta |theta - theta'|^2 with the eq. 6
weights (docs/imitation.md section 10). Prints J_tot of each reproduction.

Examples:
  apprentice imitate reproduce test/ --model m.json --from hand --out rep/
  apprentice imitate reproduce test/ --model m.json --from hand --gesture wave --out rep/ --force
  apprentice imitate reproduce test/ --model m.json --from hand --arm upper=0.30,forearm=0.28 --out rep/
  apprentice imitate reproduce test/ --model m.json --from hand --arm default,elbow=0:120 --out rep/)");
  reproduce->add_option("DATASET", r->data, kDataHelp)->required();
  reproduce->add_option("--model", r->model, "Model file (from 'imitate fit')")->required();
  reproduce->add_option("--from", r->from,
                        "Observed modalities, separated by ',' (default: all of the model's)");
  reproduce->add_option("--out", r->out, "Output folder (new or empty; see --force)")->required();
  reproduce->add_option("--gesture", r->gesture,
                        "Reproduce every demonstration by this gesture's model (default: the "
                        "recognised one)");
  reproduce->add_option(
      "--arm", r->arm,
      "Also reproduce by a 4-DOF arm: 'default' or upper=M,forearm=M,JOINT=LO:HI (deg; JOINT "
      "flexion, abduction, rotation, elbow); defaults upper 0.30 m, forearm 0.27 m and "
      "docs/kinematics.md's limits. Needs one 3-channel (hand, m/cm/mm) and one 4-channel "
      "(joints, deg/rad) modality");
  reproduce->add_flag("--force", r->force, "Replace an existing non-empty --out");
  reproduce->add_option("--json", r->json,
                        "Also write the index as JSON to FILE ('-' = stdout only)");
  reproduce->callback([&context, r] { RunReproduce(*r, context); });

  auto g = std::make_shared<GenerateSettings>();
  CLI::App* generate = imitate.add_subcommand(
      "generate", "A gesture's generalised trajectory by GMR over time, with its envelope");
  generate->footer(
      R"(GMR over time on the gesture's HMM (seed 004 section III-C): the time responsibilities of
the states from their time statistics (stored in the model by 'imitate fit'), the mean of
the states' means and its covariance, back-projected through each modality's PCA (V^T S V)
with the gesture's training mean start added (docs/imitation.md section 9). Writes into --out
index.json and GESTURE.MODALITY.csv: a time column (normalised, 0 to 1) and per channel its
mean and CHANNEL_std.

Examples:
  apprentice imitate generate --model m.json --gesture wave --out gen/
  apprentice imitate generate --model m.json --out gen/ --frames 200 --force)");
  generate->add_option("--model", g->model, "Model file (from 'imitate fit')")->required();
  generate->add_option("--gesture", g->gesture, "The gesture (default: every gesture)");
  generate->add_option("--out", g->out, "Output folder (new or empty; see --force)")->required();
  generate->add_option("--frames", g->frames, "Frames per trajectory (default: the model's)")
      ->check(CLI::Range(int64_t{2}, int64_t{100000}));
  generate->add_flag("--force", g->force, "Replace an existing non-empty --out");
  generate->callback([&context, g] { RunGenerate(*g, context); });
}

// --- report ---------------------------------------------------------------------

struct ReportSettings {
  std::string data, model, from, out, json;
  int64_t max_demonstrations = 10, max_channels = 8;
};

void RunReport(const ReportSettings& s, Context& context) {
  RefuseInputsAsOutputs({{"--out", s.out}}, [&] {
    std::vector<std::string> inputs = InputFiles(s.data);
    inputs.push_back(s.model);
    if (!s.json.empty()) inputs.push_back(s.json);
    return inputs;
  }());
  const io::ImitationModelFile file = io::ReadImitationModel(s.model);
  report::ImitationReportOptions options;
  options.observed = imitation::SubsetOf(file.model, SplitList(s.from));
  if (!s.json.empty()) options.open_set = report::ReadOpenSetRoc(s.json);
  options.max_demonstrations = static_cast<size_t>(s.max_demonstrations);
  options.max_channels = static_cast<size_t>(s.max_channels);
  options.model_name = s.model;
  options.dataset_name = s.data;
  const Dataset dataset = Load(s.data, context);
  const Provenance provenance =
      CurrentProvenance(context.command_line, std::nullopt, omp_get_max_threads());
  AsModelInput(s.data, [&] {
    report::WriteImitationReport(s.out, file.model, dataset, options, provenance);
    return 0;
  });
  fmt::print("wrote {}: {} gestures, {} demonstrations, observed {}\n", s.out,
             file.model.gestures.size(), dataset.size(),
             imitation::SubsetName(file.model, options.observed));
}

void AddReport(CLI::App& imitate, Context& context) {
  auto o = std::make_shared<ReportSettings>();
  CLI::App* cmd = imitate.add_subcommand(
      "report", "Write the HTML report of an imitation model against a dataset");
  cmd->footer(R"(One self-contained HTML page (no scripts, no network; docs/report.md). Per gesture
of the model: its BIC curve (from the table 'imitate fit' stores in the model), and per
modality the dataset's demonstrations of it (time-normalised), the Viterbi keypoints of
its first demonstration observed through --from, and the trajectory reproduced from them
with the GMR covariance envelope. Then the ROC of recognition with rejection (from the
dataset's demonstrations of gestures the model lacks, and from an open-set evaluation
result given with --json) and the J_tot matrix (gestures x models, seed 002 Fig. 11).

Examples:
  apprentice imitate report seed002 --model m.json --from hand --out report.html
  apprentice eval seed002 --method hmm-class --protocol louo --open-set 1 --json eval.json
  apprentice imitate report seed002 --model m.json --json eval.json --out report.html)");
  cmd->add_option("DATASET", o->data, kDataHelp)->required();
  cmd->add_option("--model", o->model, "Model file (from 'imitate fit')")->required();
  cmd->add_option("--out", o->out, "The HTML file to write")->required();
  cmd->add_option("--from", o->from,
                  "Observed modalities for keypoints, recognition and costs, separated by ',' "
                  "(default: all of the model's)");
  cmd->add_option("--json", o->json,
                  "An open-set evaluation result ('eval ... --open-set K --json FILE') whose "
                  "ROC the page also shows");
  cmd->add_option("--max-demos", o->max_demonstrations,
                  "Demonstrations drawn per gesture and modality")
      ->check(CLI::Range(int64_t{1}, int64_t{1000}))
      ->capture_default_str();
  cmd->add_option("--max-channels", o->max_channels, "Channels drawn per modality")
      ->check(CLI::Range(int64_t{1}, int64_t{1000}))
      ->capture_default_str();
  cmd->callback([&context, o] { RunReport(*o, context); });
}

}  // namespace

void AddImitateCommands(CLI::App& app, Context& context) {
  CLI::App* imitate = app.add_subcommand(
      "imitate",
      "Imitation from several modalities (seed 002): fit, recognize, cost, reproduce, "
      "generate, report, evaluate");
  imitate->footer(R"(Examples:
  apprentice imitate fit seed002 --modalities hand='hand_*',joints='joint_*' -o m.json
  apprentice model check m.json
  apprentice imitate recognize test/ --model m.json --from hand --reject
  apprentice imitate cost test/ --model m.json
  apprentice imitate reproduce test/ --model m.json --from hand --out rep/
  apprentice imitate generate --model m.json --gesture wave --out gen/
  apprentice imitate report test/ --model m.json --from hand --out report.html
  apprentice imitate evaluate d/ --modalities hand='hand_*',joints='joint_*' --from hand --to joints
Run 'apprentice imitate COMMAND --help' for a command's options and examples.)");
  AddFit(*imitate, context);
  AddApply(*imitate, context);
  AddReproduce(*imitate, context);
  AddReport(*imitate, context);
  AddImitateEvaluate(*imitate, context);
}

}  // namespace apprentice::cli
