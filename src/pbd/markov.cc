// SPDX-License-Identifier: Apache-2.0
#include "apprentice/pbd/markov.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::pbd {

namespace {

// Counts read from a file are bounded so that context totals cannot
// overflow int64 (2^63 / 10^12 ~ 9*10^6 entries of the maximum count).
constexpr int64_t kMaxCount = 1'000'000'000'000;

[[noreturn]] void ThrowSymbolOutOfRange(const char* what, size_t pos, int32_t symbol, int32_t v) {
  throw InvalidArgument(fmt::format(
      "{}: symbol at position {}: expected an id in [0, {}), found {}", what, pos, v, symbol));
}

}  // namespace

MarkovModel::MarkovModel(int order, int32_t vocabulary_size, MarkovOptions options)
    : order_(order), vocabulary_size_(vocabulary_size), options_(options) {
  if (order < 1 || order > 3) {
    throw InvalidArgument(fmt::format("Markov model order: expected 1, 2 or 3, found {}", order));
  }
  if (vocabulary_size < 1 || vocabulary_size > kMaxVocabularySize) {
    throw InvalidArgument(
        fmt::format("Markov model vocabulary size: expected an integer in [1, {}], found {}",
                    kMaxVocabularySize, vocabulary_size));
  }
  if (!std::isfinite(options.smoothing) || !(options.smoothing > 0)) {
    throw InvalidArgument(fmt::format(
        "Markov model smoothing: expected a finite number > 0, found {}", options.smoothing));
  }
}

MarkovModel MarkovModel::Fit(int order, int32_t vocabulary_size,
                             std::span<const std::vector<int32_t>> sequences,
                             MarkovOptions options) {
  MarkovModel m(order, vocabulary_size, options);
  // Every sequence is checked before any is counted, so the message can name
  // the sequence.
  for (size_t i = 0; i < sequences.size(); ++i) {
    for (size_t t = 0; t < sequences[i].size(); ++t) {
      const int32_t s = sequences[i][t];
      if (s < 0 || s >= vocabulary_size) {
        throw InvalidArgument(
            fmt::format("Markov model training sequence {}: symbol at position {}: expected an id "
                        "in [0, {}), found {}",
                        i, t, vocabulary_size, s));
      }
    }
  }
  for (const auto& s : sequences) m.Add(s);
  return m;
}

void MarkovModel::CheckSymbols(std::span<const int32_t> sequence, const char* what) const {
  for (size_t t = 0; t < sequence.size(); ++t) {
    if (sequence[t] < 0 || sequence[t] >= vocabulary_size_) {
      ThrowSymbolOutOfRange(what, t, sequence[t], vocabulary_size_);
    }
  }
}

uint64_t MarkovModel::ContextKey(std::span<const int32_t> symbols, size_t pos) const {
  // The k previous symbols, oldest first, in base V+1 with BEGIN = V.
  const uint64_t base = static_cast<uint64_t>(vocabulary_size_) + 1;
  uint64_t key = 0;
  for (int i = order_; i >= 1; --i) {
    const uint64_t c = pos >= static_cast<size_t>(i)
                           ? static_cast<uint64_t>(symbols[pos - static_cast<size_t>(i)])
                           : static_cast<uint64_t>(vocabulary_size_);
    key = key * base + c;
  }
  return key;
}

uint64_t MarkovModel::StartContextKey(std::span<const int32_t> symbols, size_t pos,
                                      size_t m) const {
  // k - m BEGIN markers, then symbols[pos ... pos+m-1]: the context symbol
  // pos+m would have if the sequence started at pos.
  const uint64_t base = static_cast<uint64_t>(vocabulary_size_) + 1;
  uint64_t key = 0;
  const size_t k = static_cast<size_t>(order_);
  for (size_t i = 0; i < k - m; ++i) key = key * base + static_cast<uint64_t>(vocabulary_size_);
  for (size_t i = 0; i < m; ++i) key = key * base + static_cast<uint64_t>(symbols[pos + i]);
  return key;
}

double MarkovModel::Probability(uint64_t context, int32_t symbol) const {
  // Lidstone: (c(ctx, s) + alpha) / (c(ctx) + alpha*V); an unseen context gives 1/V.
  const double alpha = options_.smoothing;
  const double v = static_cast<double>(vocabulary_size_);
  const auto total = totals_.find(context);
  if (total == totals_.end()) return 1.0 / v;
  const uint64_t key =
      context * (static_cast<uint64_t>(vocabulary_size_) + 1) + static_cast<uint64_t>(symbol);
  const auto count = counts_.find(key);
  const double c = count == counts_.end() ? 0.0 : static_cast<double>(count->second);
  return (c + alpha) / (static_cast<double>(total->second) + alpha * v);
}

size_t MarkovModel::Count(std::span<const int32_t> sequence, size_t begin, size_t end,
                          int64_t sign) {
  const uint64_t base = static_cast<uint64_t>(vocabulary_size_) + 1;
  for (size_t t = begin; t < end; ++t) {
    const uint64_t context = ContextKey(sequence, t);
    const uint64_t key = context * base + static_cast<uint64_t>(sequence[t]);
    if (sign > 0) {
      ++counts_[key];
      ++totals_[context];
      continue;
    }
    const auto count = counts_.find(key);
    if (count == counts_.end()) return t;
    const auto total = totals_.find(context);
    APPRENTICE_DEMAND(total != totals_.end() && total->second >= count->second);
    // Zero entries are erased so that Remove(Add(m, x)) == m as maps.
    if (--count->second == 0) counts_.erase(count);
    if (--total->second == 0) totals_.erase(total);
  }
  return end;
}

void MarkovModel::Add(std::span<const int32_t> sequence) {
  CheckSymbols(sequence, "Markov model Add");
  Count(sequence, 0, sequence.size(), +1);
  ++num_sequences_;
}

void MarkovModel::Remove(std::span<const int32_t> sequence) {
  CheckSymbols(sequence, "Markov model Remove");
  if (num_sequences_ == 0) {
    throw InvalidArgument(
        "Markov model Remove: expected a model holding the sequence, found a model without "
        "sequences");
  }
  const size_t failed = Count(sequence, 0, sequence.size(), -1);
  if (failed != sequence.size()) {
    // Restore the transitions already removed, so the model is unchanged.
    Count(sequence, 0, failed, +1);
    throw InvalidArgument(fmt::format(
        "Markov model Remove: expected a sequence that was added, found transition {} (symbol {}) "
        "not in the counts",
        failed, sequence[failed]));
  }
  --num_sequences_;
}

double MarkovModel::TransitionProbability(std::span<const int32_t> symbols, size_t pos) const {
  APPRENTICE_DEMAND(pos < symbols.size());
  const size_t first = pos >= static_cast<size_t>(order_) ? pos - static_cast<size_t>(order_) : 0;
  for (size_t t = first; t <= pos; ++t) {
    if (symbols[t] < 0 || symbols[t] >= vocabulary_size_) {
      ThrowSymbolOutOfRange("Markov model TransitionProbability", t, symbols[t], vocabulary_size_);
    }
  }
  return Probability(ContextKey(symbols, pos), symbols[pos]);
}

double MarkovModel::StartProbability(std::span<const int32_t> symbols, size_t pos) const {
  APPRENTICE_DEMAND(pos < symbols.size());
  const size_t k = static_cast<size_t>(order_);
  const size_t last = std::min(symbols.size(), pos + k);
  for (size_t t = pos; t < last; ++t) {
    if (symbols[t] < 0 || symbols[t] >= vocabulary_size_) {
      ThrowSymbolOutOfRange("Markov model StartProbability", t, symbols[t], vocabulary_size_);
    }
  }
  double p = 1.0;
  for (size_t m = 0; pos + m < last; ++m) {
    p *= Probability(StartContextKey(symbols, pos, m), symbols[pos + m]);
  }
  return p;
}

double MarkovModel::LogLikelihood(std::span<const int32_t> sequence) const {
  CheckSymbols(sequence, "Markov model LogLikelihood");
  // Every factor is >= alpha / (c(ctx) + alpha*V) > 0, so the sum of logs is finite
  // for any length (a product would underflow past a few hundred symbols).
  double sum = 0;
  for (size_t t = 0; t < sequence.size(); ++t) {
    sum += std::log(Probability(ContextKey(sequence, t), sequence[t]));
  }
  return sum;
}

nlohmann::ordered_json MarkovModel::ToJson() const {
  const uint64_t base = static_cast<uint64_t>(vocabulary_size_) + 1;
  const size_t k = static_cast<size_t>(order_);
  // Rows [ctx..., symbol, count] with BEGIN as -1, sorted lexicographically:
  // the hash maps' iteration order must not reach the file.
  std::vector<std::vector<int64_t>> rows;
  rows.reserve(counts_.size());
  for (const auto& [key, count] : counts_) {
    std::vector<int64_t> row(k + 2);
    row[k] = static_cast<int64_t>(key % base);
    uint64_t context = key / base;
    for (size_t i = k; i-- > 0;) {
      const uint64_t c = context % base;
      context /= base;
      row[i] = c == static_cast<uint64_t>(vocabulary_size_) ? -1 : static_cast<int64_t>(c);
    }
    row[k + 1] = count;
    rows.push_back(std::move(row));
  }
  std::sort(rows.begin(), rows.end());
  nlohmann::ordered_json counts = nlohmann::ordered_json::array();
  for (const auto& row : rows) counts.push_back(row);
  nlohmann::ordered_json j;
  j["order"] = order_;
  j["vocabulary_size"] = vocabulary_size_;
  j["smoothing"] = options_.smoothing;
  j["sequences"] = num_sequences_;
  j["counts"] = std::move(counts);
  return j;
}

MarkovModel MarkovModel::FromJson(const nlohmann::json& json, const std::string& file,
                                  const std::string& pointer) {
  const io::Json ordered(json);
  return FromJson(io::JsonValue(&ordered, std::make_shared<const std::string>(file), pointer));
}

MarkovModel MarkovModel::FromJson(const io::JsonValue& json) {
  json.CheckKeys({"order", "vocabulary_size", "smoothing", "sequences", "counts"});
  const int order = static_cast<int>(json.At("order").Int(1, 3));
  const auto v = static_cast<int32_t>(json.At("vocabulary_size").Int(1, kMaxVocabularySize));
  MarkovOptions options;
  options.smoothing = json.At("smoothing").Positive();
  MarkovModel m(order, v, options);
  m.num_sequences_ = json.At("sequences").Int(0, kMaxCount);

  const uint64_t base = static_cast<uint64_t>(v) + 1;
  const size_t k = static_cast<size_t>(order);
  const io::JsonValue counts = json.At("counts");
  const size_t n = counts.ArraySize();
  for (size_t r = 0; r < n; ++r) {
    const io::JsonValue row = counts.At(r);
    row.ArraySize(k + 2);
    uint64_t context = 0;
    bool seen_symbol = false;
    for (size_t i = 0; i < k; ++i) {
      const int64_t c = row.At(i).Int(-1, v - 1);
      // BEGIN pads the start of a sequence, so it can only precede symbols.
      if (c == -1 && seen_symbol) {
        row.At(i).Fail(
            "expected BEGIN (-1) only before the context's symbols, found -1 after a symbol");
      }
      seen_symbol = seen_symbol || c != -1;
      context = context * base + (c == -1 ? static_cast<uint64_t>(v) : static_cast<uint64_t>(c));
    }
    const int64_t symbol = row.At(k).Int(0, v - 1);
    const int64_t count = row.At(k + 1).Int(1, kMaxCount);
    const uint64_t key = context * base + static_cast<uint64_t>(symbol);
    if (!m.counts_.emplace(key, count).second) {
      row.Fail(
          fmt::format("expected each (context, symbol) once, found {} again", row.raw().dump()));
    }
    int64_t& total = m.totals_[context];
    total += count;
    if (total > kMaxCount) {
      row.Fail(fmt::format("expected a context total of at most {}, found {}", kMaxCount, total));
    }
  }
  // Every sequence with a symbol leaves exactly one transition out of B...B.
  uint64_t all_begin = 0;
  for (size_t i = 0; i < k; ++i) all_begin = all_begin * base + static_cast<uint64_t>(v);
  if (const auto it = m.totals_.find(all_begin);
      it != m.totals_.end() && it->second > m.num_sequences_) {
    json.At("sequences")
        .Fail(fmt::format(
            "expected at least as many sequences as transitions out of the BEGIN context ({}), "
            "found {}",
            it->second, m.num_sequences_));
  }
  return m;
}

}  // namespace apprentice::pbd
