// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The Optimized Multiorder Multivariate Markov Model of seed 003 section 3.2.1 for
/// every operation of one object, and single-operation recognition (section 3.2.3):
///   op = argmax_i Sigma_j W_j * P(obs_j | lambda_{i,j}).
/// One ObjectModel holds, per operation and per variable, the Markov models
/// of orders 1, 2 and 3; a VariableSetting per variable picks the order used
/// and its weight (per object, as in Fig. 15).
///
/// P(obs_j | lambda_{i,j}) is the per-symbol geometric mean probability
/// exp(log P / n), in (0, 1]: raw sequence probabilities would make the
/// weighted sum depend on how many symbols each variable produced (our
/// reading; docs/algorithms.md).

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "apprentice/core/error.h"
#include "apprentice/io/json.h"
#include "apprentice/pbd/markov.h"
#include "apprentice/pbd/recording.h"

namespace apprentice::pbd {

/// Which order of a variable's model is used and with which weight.
struct VariableSetting {
  std::string variable;
  int order = 2;        ///< 1, 2 or 3.
  double weight = 1.0;  ///< >= 0; weights are normalised to sum 1 where applied.

  friend bool operator==(const VariableSetting&, const VariableSetting&) = default;
};

struct TrainOptions {
  MarkovOptions markov;
  /// The variables to model (each a name of primitives::VariableNames() or
  /// "demo_long"); default DefaultModelVariables().
  std::vector<std::string> variables = DefaultModelVariables();
  int initial_order = 2;  ///< Starting order of every variable (section 4: 2nd order mostly best).
  /// The vocabulary size V of each variable's models, by variable name: the
  /// information system's (InformationSystem::vocabularies, from its
  /// primitives.json streams; pbd::ForSetUp fills it). A variable not named
  /// has its fixed vocabulary, primitives::VariableVocabulary (demo_long: of
  /// the default merged variables, 311 symbols). V is the alpha*V of the
  /// Lidstone estimate (markov.h), so it must count only the symbols the
  /// set-up can produce.
  std::map<std::string, int32_t> vocabulary_sizes;
};

/// The vocabulary size of `variable`: `sizes`' entry, else the size of
/// primitives::VariableVocabulary(variable).
/// @throws InvalidArgument for an unknown variable not in `sizes`.
int32_t ModelVocabularySize(const std::map<std::string, int32_t>& sizes,
                            const std::string& variable);

/// Every operation model of one object: seed 003 section 3.2.1's "Multiorder
/// Multivariate Markov Model" lambda_i of every operation i, made of one model
/// lambda_{i,j} per variable j and order 1-3, and the settings (order, weight W_j)
/// that choose one order per variable.
///
/// The models are immutable and shared between copies, so WithSettings (the
/// weight search of optimise.h) costs O(variables), not a copy of the counts.
///
/// @code
/// ObjectModel m = ObjectModel::Train("bottle_big", {"G", "P"}, {grasps, places});
/// OperationScores s = RecogniseOperation(m, recording);  // s.best: 0 = "G"
/// @endcode
class ObjectModel {
 public:
  /// Fits orders 1-3 of every variable of every operation from its
  /// demonstrations (`demonstrations[i]` are operation i's). Settings start
  /// at equal weights and TrainOptions::initial_order.
  /// @throws InvalidArgument for no operations, empty or repeated operation
  ///   names, a demonstration count other than the operations', an operation
  ///   without demonstrations, unknown or repeated variables, an
  ///   initial_order outside 1-3, a recording lacking a variable, or a symbol
  ///   outside its variable's vocabulary (ModelVocabularySize of
  ///   TrainOptions::vocabulary_sizes).
  static ObjectModel Train(std::string object, std::vector<std::string> operations,
                           const std::vector<std::vector<PrimitiveRecording>>& demonstrations,
                           const TrainOptions& options = {});

  const std::string& object() const { return object_; }
  const std::vector<std::string>& operations() const { return operations_; }
  int32_t num_operations() const { return static_cast<int32_t>(operations_.size()); }
  const std::vector<std::string>& variables() const { return variables_; }
  const std::vector<VariableSetting>& settings() const { return settings_; }
  /// The same models with other settings (one per variable, same order of
  /// variables). @throws InvalidArgument for a mismatch, an order outside
  /// 1-3, a negative or non-finite weight, or all weights 0.
  ObjectModel WithSettings(std::vector<VariableSetting> settings) const;

  /// Operation `op`'s model of variable index `var` at `order`.
  /// @pre op < num_operations(), var < variables().size(), order  in  1-3 (aborts otherwise).
  const MarkovModel& markov(int32_t op, size_t var, int order) const {
    APPRENTICE_DEMAND(op >= 0 && op < num_operations() && var < variables_.size() && order >= 1 &&
                      order <= 3);
    return (*models_)[static_cast<size_t>(op)][var][static_cast<size_t>(order - 1)];
  }
  /// The settings' weights normalised to sum 1.
  std::vector<double> NormalisedWeights() const;

  /// The model with demonstration `demo` of operation `op` removed from its
  /// counts, every order of every variable (for leave-one-out); the other
  /// operations' models are shared, not copied.
  /// @throws InvalidArgument for an operation index out of range, a
  ///   recording lacking a variable, or one that is not among operation
  ///   `op`'s training demonstrations.
  ObjectModel WithoutDemonstration(int32_t op, const PrimitiveRecording& demo) const;

  /// {"object", "operations", "variables", "settings", "models": {op: {var: [m1, m2, m3]}}};
  /// each Markov model records its vocabulary_size.
  nlohmann::ordered_json ToJson() const;
  /// Every model's vocabulary_size must be ModelVocabularySize(vocabulary_sizes,
  /// its variable): the information system's, as for Train.
  /// @throws InputError at `file` + JSON pointer, for a vocabulary size
  ///   other than expected naming both and asking to retrain.
  static ObjectModel FromJson(const nlohmann::json& json, const std::string& file,
                              const std::map<std::string, int32_t>& vocabulary_sizes = {});
  /// The same from a located cursor.
  static ObjectModel FromJson(const io::JsonValue& json,
                              const std::map<std::string, int32_t>& vocabulary_sizes = {});

 private:
  std::string object_;
  std::vector<std::string> operations_;
  std::vector<std::string> variables_;
  std::vector<VariableSetting> settings_;
  // (*models_)[op][var][order - 1]; shared by copies and never modified once
  // built (WithoutDemonstration builds a new table).
  using Models = std::vector<std::vector<std::vector<MarkovModel>>>;
  std::shared_ptr<const Models> models_;
};

/// Refuses models over another vocabulary before they are assembled, so that
/// the error names the file they came from: `models` maps each variable to
/// its Markov models (markov.json's "models" of one operation), each
/// vocabulary_size must be ModelVocabularySize(vocabulary_sizes, variable).
/// Malformed members and unknown variables are left to ObjectModel::FromJson.
/// @throws InputError at the first other vocabulary_size, expected versus
///   found, asking to retrain.
void CheckVocabularySizes(const io::JsonValue& models,
                          const std::map<std::string, int32_t>& vocabulary_sizes);

/// Scores of one demonstration against every operation.
struct OperationScores {
  std::vector<double> scores;  ///< Sigma_j W~_j * P_bar(obs_j | lambda_{i,j}), per operation.
  int32_t best = 0;            ///< argmax (lowest index on ties).
  int32_t runner_up = -1;      ///< Second best; -1 with a single operation.
  double margin = 0;           ///< scores[best] - scores[runner_up] (0 if none).
};

/// Single operation recognition (section 3.2.3): op = argmax_i Sigma_j W~_j * P_bar(obs_j |
/// lambda_{i,j}), with P_bar = exp(log P / n_j) the per-symbol geometric mean of the
/// transition probabilities (so that variables with many symbols do not
/// vanish next to variables with few) and W~ the normalised weights of the
/// settings, at the settings' orders. Variables with no symbols are skipped
/// and the remaining weights renormalised; when those weights are all 0 every
/// score is 0 (best = 0).
/// @throws InvalidArgument if the recording lacks a modelled variable, has no
///   symbol in any of them, or holds a symbol outside a vocabulary.
OperationScores RecogniseOperation(const ObjectModel& model, const PrimitiveRecording& demo);

/// Rows: true operation, columns: recognised operation; counts.
struct ConfusionMatrix {
  std::vector<std::string> operations;
  Eigen::MatrixXd counts;  ///< num_operations x num_operations.

  /// Row-normalised (each row sums to 1; an empty row stays 0).
  Eigen::MatrixXd RowNormalised() const;
  /// trace / total (0 when empty).
  double Accuracy() const;
  /// {"operations": [...], "counts": [[...]...]} (integral counts as integers).
  nlohmann::ordered_json ToJson() const;
  /// @throws InputError at `file` + JSON pointer: unknown members, empty or
  ///   repeated names, a non-square matrix or negative / non-finite entries.
  static ConfusionMatrix FromJson(const nlohmann::json& json, const std::string& file);
  static ConfusionMatrix FromJson(const io::JsonValue& json);
};

struct ConfusionOptions {
  /// OpenMP threads; 0 = OpenMP's default. The result does not depend on it.
  int threads = 0;
};

/// section 3.2.2: every demonstration is recognised by the models trained without
/// it. `demonstrations[i]` as for Train (the same recordings the model was
/// trained on). Deterministic; parallel over operations, each writing only
/// its own row.
/// @throws InvalidArgument for a demonstration count other than the
///   operations', or a recording as RecogniseOperation / WithoutDemonstration.
ConfusionMatrix LeaveOneOutConfusion(
    const ObjectModel& model, const std::vector<std::vector<PrimitiveRecording>>& demonstrations,
    const ConfusionOptions& options = {});

}  // namespace apprentice::pbd
