// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/object_model.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/primitives/streams.h"

namespace apprentice::pbd {

namespace {

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

void CheckNames(const std::vector<std::string>& names, const char* what) {
  if (names.empty())
    throw InvalidArgument(fmt::format("{}: expected at least one, found none", what));
  std::set<std::string> seen;
  for (const auto& n : names) {
    if (n.empty())
      throw InvalidArgument(fmt::format("{}: expected non-empty names, found \"\"", what));
    if (!seen.insert(n).second) {
      throw InvalidArgument(
          fmt::format("{}: expected each name once, found {} twice", what, QuoteFound(n)));
    }
  }
}

// The recording's sequence of every model variable, in the model's order,
// with every symbol checked against the variable's vocabulary so that the
// message can name the recording and the variable.
std::vector<const SymbolSequence*> Sequences(const std::vector<std::string>& variables,
                                             const std::vector<int32_t>& vocabulary_sizes,
                                             const PrimitiveRecording& demo) {
  std::vector<const SymbolSequence*> out;
  out.reserve(variables.size());
  for (size_t j = 0; j < variables.size(); ++j) {
    const SymbolSequence& s = demo.variable(variables[j]);
    for (size_t t = 0; t < s.symbols.size(); ++t) {
      if (s.symbols[t] < 0 || s.symbols[t] >= vocabulary_sizes[j]) {
        throw InvalidArgument(fmt::format(
            "recording {}, variable {}: symbol at position {}: expected an id in [0, {}), found {}",
            demo.id, variables[j], t, vocabulary_sizes[j], s.symbols[t]));
      }
    }
    out.push_back(&s);
  }
  return out;
}

std::vector<int32_t> VocabularySizes(const ObjectModel& m) {
  std::vector<int32_t> sizes;
  for (size_t j = 0; j < m.variables().size(); ++j) {
    sizes.push_back(m.markov(0, j, 1).vocabulary_size());
  }
  return sizes;
}

// Seed 003 section 3.2.3: scores[i] = Sigma_j W~_j * P_bar(obs_j | lambda_ij) with P_bar the
// per-symbol geometric mean exp(log P / n). `model_of(i, j)` is the model of
// operation i, variable j at the chosen order. No allocation.
template <class ModelOf>
void ScoreInto(std::span<const SymbolSequence* const> sequences, std::span<const double> weights,
               const std::string& id, ModelOf&& model_of, std::span<double> scores) {
  double total_weight = 0;
  bool any_symbol = false;
  for (size_t j = 0; j < sequences.size(); ++j) {
    if (sequences[j]->size() == 0) continue;
    any_symbol = true;
    total_weight += weights[j];
  }
  if (!any_symbol) {
    throw InvalidArgument(fmt::format(
        "recording {}: expected at least one symbol in a modelled variable, found none", id));
  }
  for (size_t i = 0; i < scores.size(); ++i) {
    double score = 0;
    if (total_weight > 0) {
      for (size_t j = 0; j < sequences.size(); ++j) {
        const size_t n = sequences[j]->size();
        if (n == 0 || weights[j] == 0) continue;
        const double log_p = model_of(i, j).LogLikelihood(sequences[j]->symbols);
        score += weights[j] / total_weight * std::exp(log_p / static_cast<double>(n));
      }
    }
    scores[i] = score;
  }
}

OperationScores Ranked(std::vector<double> scores) {
  OperationScores out;
  out.scores = std::move(scores);
  const auto n = static_cast<int32_t>(out.scores.size());
  for (int32_t i = 1; i < n; ++i) {
    if (out.scores[static_cast<size_t>(i)] > out.scores[static_cast<size_t>(out.best)])
      out.best = i;
  }
  for (int32_t i = 0; i < n; ++i) {
    if (i == out.best) continue;
    if (out.runner_up < 0 ||
        out.scores[static_cast<size_t>(i)] > out.scores[static_cast<size_t>(out.runner_up)]) {
      out.runner_up = i;
    }
  }
  if (out.runner_up >= 0) {
    out.margin =
        out.scores[static_cast<size_t>(out.best)] - out.scores[static_cast<size_t>(out.runner_up)];
  }
  return out;
}

void CheckSettings(const std::vector<std::string>& variables,
                   const std::vector<VariableSetting>& settings) {
  if (settings.size() != variables.size()) {
    throw InvalidArgument(fmt::format("settings: expected one per variable ({}), found {}",
                                      variables.size(), settings.size()));
  }
  double sum = 0;
  for (size_t j = 0; j < settings.size(); ++j) {
    const VariableSetting& s = settings[j];
    if (s.variable != variables[j]) {
      throw InvalidArgument(fmt::format("settings[{}]: expected variable {}, found {}", j,
                                        variables[j], QuoteFound(s.variable)));
    }
    if (s.order < 1 || s.order > 3) {
      throw InvalidArgument(fmt::format("settings[{}] ({}): order: expected 1, 2 or 3, found {}", j,
                                        s.variable, s.order));
    }
    if (!std::isfinite(s.weight) || s.weight < 0) {
      throw InvalidArgument(
          fmt::format("settings[{}] ({}): weight: expected a finite number >= 0, found {}", j,
                      s.variable, s.weight));
    }
    sum += s.weight;
  }
  if (!(sum > 0)) {
    throw InvalidArgument("settings: expected at least one weight > 0, found every weight 0");
  }
}

// The alpha*V of the Lidstone estimate: a model over another vocabulary
// (another set-up or other demo_long variables) would give other
// likelihoods, and its ids would name other symbols.
std::string VocabularyMismatch(const std::string& variable, int64_t expected, int64_t found) {
  return fmt::format(
      "expected {} (the size of {}'s vocabulary in the information system's set-up), found {}: "
      "the models were trained with another set-up or other demo_long variables; retrain "
      "(`apprentice pbd train`)",
      expected, variable, found);
}

nlohmann::ordered_json Count(double value) {
  // Integral counts (leave-one-out's) read best as integers.
  if (value == std::floor(value) && std::abs(value) < 9e15) {
    return static_cast<int64_t>(value);
  }
  return io::FiniteNumber(value, "confusion matrix entry");
}

}  // namespace

// ---------------------------------------------------------------------------
// ObjectModel

int32_t ModelVocabularySize(const std::map<std::string, int32_t>& sizes,
                            const std::string& variable) {
  if (auto it = sizes.find(variable); it != sizes.end()) return it->second;
  return primitives::VariableVocabulary(variable).size();
}

ObjectModel ObjectModel::Train(std::string object, std::vector<std::string> operations,
                               const std::vector<std::vector<PrimitiveRecording>>& demonstrations,
                               const TrainOptions& options) {
  CheckNames(operations, "object model operations");
  CheckNames(options.variables, "object model variables");
  if (demonstrations.size() != operations.size()) {
    throw InvalidArgument(
        fmt::format("object model demonstrations: expected one list per operation ({}), found {}",
                    operations.size(), demonstrations.size()));
  }
  if (options.initial_order < 1 || options.initial_order > 3) {
    throw InvalidArgument(
        fmt::format("initial_order: expected 1, 2 or 3, found {}", options.initial_order));
  }
  std::vector<int32_t> sizes;
  for (const auto& v : options.variables) {
    sizes.push_back(ModelVocabularySize(options.vocabulary_sizes, v));
  }

  ObjectModel m;
  m.object_ = std::move(object);
  m.operations_ = std::move(operations);
  m.variables_ = options.variables;
  for (const auto& v : m.variables_) {
    m.settings_.push_back({.variable = v, .order = options.initial_order, .weight = 1.0});
  }
  auto models = std::make_shared<Models>();
  for (size_t i = 0; i < m.operations_.size(); ++i) {
    if (demonstrations[i].empty()) {
      throw InvalidArgument(fmt::format(
          "operation {}: expected at least one demonstration, found none", m.operations_[i]));
    }
    std::vector<std::vector<const SymbolSequence*>> seqs;
    for (const auto& demo : demonstrations[i]) {
      seqs.push_back(Sequences(m.variables_, sizes, demo));
    }
    auto& per_var = models->emplace_back();
    for (size_t j = 0; j < m.variables_.size(); ++j) {
      auto& orders = per_var.emplace_back();
      for (int k = 1; k <= 3; ++k) {
        MarkovModel model(k, sizes[j], options.markov);
        for (const auto& s : seqs) model.Add(s[j]->symbols);
        orders.push_back(std::move(model));
      }
    }
  }
  m.models_ = std::move(models);
  return m;
}

void CheckVocabularySizes(const io::JsonValue& models,
                          const std::map<std::string, int32_t>& vocabulary_sizes) {
  if (!models.is_object()) return;
  for (const std::string& variable : models.Keys()) {
    int32_t expected = 0;
    try {
      expected = ModelVocabularySize(vocabulary_sizes, variable);
    } catch (const InvalidArgument&) {
      continue;  // an unknown variable: FromJson names it
    }
    const io::JsonValue orders = models.At(variable);
    if (!orders.is_array()) continue;
    for (size_t k = 0; k < orders.raw().size(); ++k) {
      const io::JsonValue model = orders.At(k);
      if (!model.is_object()) continue;
      const std::optional<io::JsonValue> size = model.Find("vocabulary_size");
      if (!size || !size->raw().is_number_integer()) continue;
      const auto found = size->raw().get<int64_t>();
      if (found != expected) size->Fail(VocabularyMismatch(variable, expected, found));
    }
  }
}

ObjectModel ObjectModel::WithSettings(std::vector<VariableSetting> settings) const {
  CheckSettings(variables_, settings);
  ObjectModel m = *this;
  m.settings_ = std::move(settings);
  return m;
}

std::vector<double> ObjectModel::NormalisedWeights() const {
  double sum = 0;
  for (const auto& s : settings_) sum += s.weight;
  std::vector<double> w;
  w.reserve(settings_.size());
  for (const auto& s : settings_) w.push_back(s.weight / sum);
  return w;
}

ObjectModel ObjectModel::WithoutDemonstration(int32_t op, const PrimitiveRecording& demo) const {
  if (op < 0 || op >= num_operations()) {
    throw InvalidArgument(fmt::format("operation index: expected an integer in [0, {}), found {}",
                                      num_operations(), op));
  }
  const auto seqs = Sequences(variables_, VocabularySizes(*this), demo);
  // Copy only operation op's models; the others stay shared.
  auto models = std::make_shared<Models>(*models_);
  auto& own = (*models)[static_cast<size_t>(op)];
  for (size_t j = 0; j < variables_.size(); ++j) {
    for (auto& model : own[j]) {
      try {
        model.Remove(seqs[j]->symbols);
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(fmt::format(
            "operation {}, variable {}: expected recording {} among the training demonstrations: "
            "{}",
            operations_[static_cast<size_t>(op)], variables_[j], demo.id, e.what()));
      }
    }
  }
  ObjectModel m = *this;
  m.models_ = std::move(models);
  return m;
}

nlohmann::ordered_json ObjectModel::ToJson() const {
  nlohmann::ordered_json j;
  j["object"] = object_;
  j["operations"] = operations_;
  j["variables"] = variables_;
  nlohmann::ordered_json settings = nlohmann::ordered_json::array();
  for (const auto& s : settings_) {
    nlohmann::ordered_json e;
    e["variable"] = s.variable;
    e["order"] = s.order;
    e["weight"] = io::FiniteNumber(s.weight, "variable weight");
    settings.push_back(std::move(e));
  }
  j["settings"] = std::move(settings);
  nlohmann::ordered_json models = nlohmann::ordered_json::object();
  for (size_t i = 0; i < operations_.size(); ++i) {
    nlohmann::ordered_json per_var = nlohmann::ordered_json::object();
    for (size_t v = 0; v < variables_.size(); ++v) {
      nlohmann::ordered_json orders = nlohmann::ordered_json::array();
      for (const auto& model : (*models_)[i][v]) orders.push_back(model.ToJson());
      per_var[variables_[v]] = std::move(orders);
    }
    models[operations_[i]] = std::move(per_var);
  }
  j["models"] = std::move(models);
  return j;
}

ObjectModel ObjectModel::FromJson(const nlohmann::json& json, const std::string& file,
                                  const std::map<std::string, int32_t>& vocabulary_sizes) {
  const io::Json ordered(json);
  return FromJson(io::JsonValue(&ordered, std::make_shared<const std::string>(file), ""),
                  vocabulary_sizes);
}

ObjectModel ObjectModel::FromJson(const io::JsonValue& json,
                                  const std::map<std::string, int32_t>& vocabulary_sizes) {
  json.CheckKeys({"object", "operations", "variables", "settings", "models"});
  ObjectModel m;
  m.object_ = json.At("object").Name();
  const auto names = [](const io::JsonValue& v, const char* what) {
    std::vector<std::string> out = v.Strings();
    try {
      CheckNames(out, what);
    } catch (const InvalidArgument& e) {
      v.Fail(e.what());
    }
    return out;
  };
  m.operations_ = names(json.At("operations"), "operations");
  m.variables_ = names(json.At("variables"), "variables");
  std::vector<int32_t> sizes;
  for (size_t j = 0; j < m.variables_.size(); ++j) {
    try {
      sizes.push_back(ModelVocabularySize(vocabulary_sizes, m.variables_[j]));
    } catch (const InvalidArgument& e) {
      json.At("variables").At(j).Fail(e.what());
    }
  }

  const io::JsonValue settings = json.At("settings");
  settings.ArraySize(m.variables_.size());
  for (size_t j = 0; j < m.variables_.size(); ++j) {
    const io::JsonValue s = settings.At(j);
    s.CheckKeys({"variable", "order", "weight"});
    VariableSetting setting;
    setting.variable = s.At("variable").String();
    if (setting.variable != m.variables_[j]) {
      s.At("variable")
          .Fail(fmt::format("expected variable {} (the variables' order), found {}",
                            m.variables_[j], QuoteFound(setting.variable)));
    }
    setting.order = static_cast<int>(s.At("order").Int(1, 3));
    setting.weight = s.At("weight").Number();
    if (setting.weight < 0) {
      s.At("weight").Fail(fmt::format("expected a weight >= 0, found {}", setting.weight));
    }
    m.settings_.push_back(std::move(setting));
  }
  try {
    CheckSettings(m.variables_, m.settings_);
  } catch (const InvalidArgument& e) {
    settings.Fail(e.what());
  }

  const io::JsonValue models = json.At("models");
  // Members are looked up by name: a document read into nlohmann::json (a
  // std::map) has its keys sorted, not in the operations' order.
  if (models.Keys().size() != m.operations_.size()) {
    models.Fail(fmt::format("expected one member per operation ({}), found {} members",
                            Join(m.operations_), models.Keys().size()));
  }
  auto table = std::make_shared<Models>();
  for (const auto& op : m.operations_) {
    const io::JsonValue per_var = models.At(op);
    if (per_var.Keys().size() != m.variables_.size()) {
      per_var.Fail(fmt::format("expected one member per variable ({}), found {} members",
                               Join(m.variables_), per_var.Keys().size()));
    }
    auto& vars = table->emplace_back();
    for (size_t j = 0; j < m.variables_.size(); ++j) {
      const io::JsonValue orders = per_var.At(m.variables_[j]);
      orders.ArraySize(3);
      auto& list = vars.emplace_back();
      for (size_t k = 0; k < 3; ++k) {
        MarkovModel model = MarkovModel::FromJson(orders.At(k));
        if (model.order() != static_cast<int>(k) + 1) {
          orders.At(k).At("order").Fail(
              fmt::format("expected order {} at index {}, found {}", k + 1, k, model.order()));
        }
        if (model.vocabulary_size() != sizes[j]) {
          orders.At(k)
              .At("vocabulary_size")
              .Fail(VocabularyMismatch(m.variables_[j], sizes[j], model.vocabulary_size()));
        }
        list.push_back(std::move(model));
      }
    }
  }
  m.models_ = std::move(table);
  return m;
}

// ---------------------------------------------------------------------------
// Recognition

OperationScores RecogniseOperation(const ObjectModel& model, const PrimitiveRecording& demo) {
  const auto seqs = Sequences(model.variables(), VocabularySizes(model), demo);
  const std::vector<double> weights = model.NormalisedWeights();
  std::vector<double> scores(static_cast<size_t>(model.num_operations()));
  const auto& settings = model.settings();
  ScoreInto(
      seqs, weights, demo.id,
      [&](size_t i, size_t j) -> const MarkovModel& {
        return model.markov(static_cast<int32_t>(i), j, settings[j].order);
      },
      scores);
  return Ranked(std::move(scores));
}

Eigen::MatrixXd ConfusionMatrix::RowNormalised() const {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(counts.rows(), counts.cols());
  for (Eigen::Index r = 0; r < counts.rows(); ++r) {
    double sum = 0;
    for (Eigen::Index c = 0; c < counts.cols(); ++c) sum += counts(r, c);
    if (sum <= 0) continue;
    for (Eigen::Index c = 0; c < counts.cols(); ++c) out(r, c) = counts(r, c) / sum;
  }
  return out;
}

double ConfusionMatrix::Accuracy() const {
  double trace = 0, total = 0;
  for (Eigen::Index r = 0; r < counts.rows(); ++r) {
    for (Eigen::Index c = 0; c < counts.cols(); ++c) {
      total += counts(r, c);
      if (r == c) trace += counts(r, c);
    }
  }
  return total > 0 ? trace / total : 0.0;
}

nlohmann::ordered_json ConfusionMatrix::ToJson() const {
  APPRENTICE_DEMAND(counts.rows() == static_cast<Eigen::Index>(operations.size()) &&
                    counts.cols() == counts.rows());
  nlohmann::ordered_json j;
  j["operations"] = operations;
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (Eigen::Index r = 0; r < counts.rows(); ++r) {
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (Eigen::Index c = 0; c < counts.cols(); ++c) row.push_back(Count(counts(r, c)));
    rows.push_back(std::move(row));
  }
  j["counts"] = std::move(rows);
  return j;
}

ConfusionMatrix ConfusionMatrix::FromJson(const nlohmann::json& json, const std::string& file) {
  const io::Json ordered(json);
  return FromJson(io::JsonValue(&ordered, std::make_shared<const std::string>(file), ""));
}

ConfusionMatrix ConfusionMatrix::FromJson(const io::JsonValue& json) {
  json.CheckKeys({"operations", "counts"});
  ConfusionMatrix m;
  const io::JsonValue ops = json.At("operations");
  m.operations = ops.Strings();
  try {
    CheckNames(m.operations, "operations");
  } catch (const InvalidArgument& e) {
    ops.Fail(e.what());
  }
  const auto n = static_cast<Eigen::Index>(m.operations.size());
  const io::JsonValue counts = json.At("counts");
  m.counts = counts.Matrix(n, n);
  for (Eigen::Index r = 0; r < n; ++r) {
    for (Eigen::Index c = 0; c < n; ++c) {
      if (m.counts(r, c) < 0) {
        counts.At(static_cast<size_t>(r))
            .At(static_cast<size_t>(c))
            .Fail(fmt::format("expected a count >= 0, found {}", m.counts(r, c)));
      }
    }
  }
  return m;
}

ConfusionMatrix LeaveOneOutConfusion(
    const ObjectModel& model, const std::vector<std::vector<PrimitiveRecording>>& demonstrations,
    const ConfusionOptions& options) {
  const int32_t ops = model.num_operations();
  if (demonstrations.size() != static_cast<size_t>(ops)) {
    throw InvalidArgument(
        fmt::format("leave-one-out demonstrations: expected one list per operation ({}), found {}",
                    ops, demonstrations.size()));
  }
  if (options.threads < 0) {
    throw InvalidArgument(
        fmt::format("threads: expected an integer >= 0, found {}", options.threads));
  }
  const size_t nv = model.variables().size();
  const auto& settings = model.settings();
  const std::vector<double> weights = model.NormalisedWeights();
  const std::vector<int32_t> sizes = VocabularySizes(model);
  // Each operation writes only its own row and its own error slot, so the
  // result is the same for any number of threads and any schedule.
  std::vector<std::vector<int64_t>> rows(static_cast<size_t>(ops),
                                         std::vector<int64_t>(static_cast<size_t>(ops), 0));
  ParallelFor(ops, options.threads, [&](int64_t job) {
    const auto i = static_cast<int32_t>(job);
    // section 3.2.2: "the models of that operation are recalculated excluding the
    // evaluated demo". Counts are exact, so removing the demo's counts
    // from a copy of operation i's chosen-order models equals re-training
    // without it; the other operations' models are used as they are.
    std::vector<MarkovModel> own;
    own.reserve(nv);
    for (size_t j = 0; j < nv; ++j) own.push_back(model.markov(i, j, settings[j].order));
    std::vector<double> scores(static_cast<size_t>(ops));
    for (const PrimitiveRecording& demo : demonstrations[static_cast<size_t>(i)]) {
      const auto seqs = Sequences(model.variables(), sizes, demo);
      for (size_t j = 0; j < nv; ++j) {
        try {
          own[j].Remove(seqs[j]->symbols);
        } catch (const InvalidArgument& e) {
          throw InvalidArgument(fmt::format(
              "operation {}, variable {}: expected recording {} among the training "
              "demonstrations: {}",
              model.operations()[static_cast<size_t>(i)], model.variables()[j], demo.id, e.what()));
        }
      }
      ScoreInto(
          seqs, weights, demo.id,
          [&](size_t op, size_t j) -> const MarkovModel& {
            return op == static_cast<size_t>(i)
                       ? own[j]
                       : model.markov(static_cast<int32_t>(op), j, settings[j].order);
          },
          scores);
      const OperationScores ranked = Ranked(scores);
      ++rows[static_cast<size_t>(i)][static_cast<size_t>(ranked.best)];
      for (size_t j = 0; j < nv; ++j) own[j].Add(seqs[j]->symbols);
    }
  });
  ConfusionMatrix out;
  out.operations = model.operations();
  out.counts = Eigen::MatrixXd::Zero(ops, ops);
  for (int32_t i = 0; i < ops; ++i) {
    for (int32_t c = 0; c < ops; ++c) {
      out.counts(i, c) = static_cast<double>(rows[static_cast<size_t>(i)][static_cast<size_t>(c)]);
    }
  }
  return out;
}

}  // namespace apprentice::pbd
