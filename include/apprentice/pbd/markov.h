// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Markov models of order 1, 2 and 3 over the symbols of one primitive
/// variable (seed 003 section 3.2.1: "the first, second, and third order Markov
/// Models of all the primitive variables").
///
/// Conventions (our choices where the seed is silent; docs/algorithms.md):
/// - An order-k model is a table of counts c(context, symbol) over contexts
///   of k previous symbols. Every training sequence is preceded by k copies
///   of a BEGIN marker, so the initial probabilities are the transitions out
///   of the BEGIN contexts: P(s_0 | B...B), P(s_1 | B...B s_0) ..., and one table holds
///   both the "starting" and the "transition" probabilities of seed 003 Algorithm 1.
/// - Lidstone smoothing for unseen transitions: P(s | ctx) = (c(ctx, s) + alpha) /
///   (c(ctx) + alpha*V), V the vocabulary size, alpha = MarkovOptions::smoothing.
/// - Counts are exact integers, so leave-one-out (the section 3.2.2 confusion matrix)
///   removes one sequence's counts instead of re-training.

#include <cstdint>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "apprentice/io/json.h"

namespace apprentice::pbd {

struct MarkovOptions {
  /// alpha of the Lidstone estimate; > 0 so that no sequence has probability 0.
  double smoothing = 0.1;

  friend bool operator==(const MarkovOptions&, const MarkovOptions&) = default;
};

/// Order-k Markov model with its counts. Symbols are ids in [0, V).
///
/// @code
/// MarkovModel m = MarkovModel::Fit(2, 3, std::vector<std::vector<int32_t>>{{0, 1, 2}, {0, 2}});
/// double p = m.TransitionProbability(std::vector<int32_t>{0, 1, 2}, 2);  // P(2 | 0 1)
/// @endcode
///
/// Lookups are one or two hash probes on packed integer keys and never
/// allocate, so a model can be queried from many threads at once.
class MarkovModel {
 public:
  /// Largest vocabulary: the packed keys (V+1)^(k+1) must fit 64 bits for k = 3.
  static constexpr int32_t kMaxVocabularySize = 65535;

  /// An empty model (no counts) of order k  in  {1, 2, 3} over V >= 1 symbols.
  /// @throws InvalidArgument for another order, V outside [1,
  ///   kMaxVocabularySize] or alpha <= 0 / non-finite.
  MarkovModel(int order, int32_t vocabulary_size, MarkovOptions options = {});

  /// Counts of `sequences` (each symbol in [0, V)). @throws InvalidArgument
  /// naming the sequence and position of a symbol outside the vocabulary.
  static MarkovModel Fit(int order, int32_t vocabulary_size,
                         std::span<const std::vector<int32_t>> sequences,
                         MarkovOptions options = {});

  /// Adds one sequence's counts. An empty sequence counts as a sequence
  /// without transitions. @throws InvalidArgument (and changes nothing) for a
  /// symbol outside [0, V).
  void Add(std::span<const int32_t> sequence);
  /// Removes one sequence's counts (the inverse of Add: Remove(Add(m, x)) ==
  /// m). @throws InvalidArgument (and changes nothing) for a symbol outside
  /// [0, V), or when the counts do not hold the sequence's transitions (it was
  /// not added).
  void Remove(std::span<const int32_t> sequence);

  int order() const { return order_; }
  int32_t vocabulary_size() const { return vocabulary_size_; }
  const MarkovOptions& options() const { return options_; }
  int64_t num_sequences() const { return num_sequences_; }

  /// P(symbols[pos] | the k symbols before it), BEGIN-padded where pos < k.
  /// @pre pos < symbols.size(). @throws InvalidArgument for a symbol of the
  ///   context outside [0, V).
  double TransitionProbability(std::span<const int32_t> symbols, size_t pos) const;
  /// The probability that an operation *starts* at `pos`: the product over
  /// m = 0 ... k-1 (while pos + m < size) of P(symbols[pos+m] | B^{k-m},
  /// symbols[pos ... pos+m-1]) -- the BEGIN transitions applied from `pos`.
  double StartProbability(std::span<const int32_t> symbols, size_t pos) const;
  /// log P(sequence) = Sigma_t log TransitionProbability(sequence, t) (BEGIN
  /// padded, no end marker). 0 for an empty sequence.
  double LogLikelihood(std::span<const int32_t> sequence) const;

  /// {"order", "vocabulary_size", "smoothing", "sequences", "counts": [[ctx..., symbol, count]...]}
  /// (BEGIN written as -1), sorted, so equal models give equal bytes.
  nlohmann::ordered_json ToJson() const;
  /// @throws InputError at `file` + JSON pointer for a malformed model.
  static MarkovModel FromJson(const nlohmann::json& json, const std::string& file,
                              const std::string& pointer);
  /// The same from a located cursor (keeps the cursor's file and pointer).
  static MarkovModel FromJson(const io::JsonValue& json);

  friend bool operator==(const MarkovModel&, const MarkovModel&) = default;

 private:
  // Context key: the k previous symbols, BEGIN = V, packed base (V+1).
  uint64_t ContextKey(std::span<const int32_t> symbols, size_t pos) const;
  uint64_t StartContextKey(std::span<const int32_t> symbols, size_t pos, size_t m) const;
  double Probability(uint64_t context, int32_t symbol) const;
  // Adds `sign` (+/-1) to the counts of transitions [begin, end) of `sequence`;
  // returns the first transition whose count would become negative (then
  // transitions [begin, returned) have been applied), or `end`.
  size_t Count(std::span<const int32_t> sequence, size_t begin, size_t end, int64_t sign);
  void CheckSymbols(std::span<const int32_t> sequence, const char* what) const;

  int order_ = 1;
  int32_t vocabulary_size_ = 1;
  MarkovOptions options_;
  int64_t num_sequences_ = 0;
  // (context key * (V+1) + symbol) -> count, and context key -> total.
  std::unordered_map<uint64_t, int64_t> counts_;
  std::unordered_map<uint64_t, int64_t> totals_;
};

}  // namespace apprentice::pbd
