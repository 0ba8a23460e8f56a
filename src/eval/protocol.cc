// SPDX-License-Identifier: Apache-2.0
#include "apprentice/eval/protocol.h"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <string>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/error.h"

namespace apprentice::eval {

namespace {

// The predictions of all folds in dataset order (by index).
std::vector<TrialPrediction> InDatasetOrder(std::vector<std::pair<size_t, TrialPrediction>> all) {
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<TrialPrediction> out;
  for (auto& p : all) out.push_back(std::move(p.second));
  return out;
}

}  // namespace

void CombineFolds(std::vector<SegmentationFoldOutcome> outcomes, SegmentationResult& result) {
  std::vector<std::pair<size_t, TrialPrediction>> all, top;
  for (SegmentationFoldOutcome& o : outcomes) {
    for (auto& p : o.predictions) all.push_back(std::move(p));
    for (auto& p : o.top_predictions) top.push_back(std::move(p));
    result.folds.push_back(std::move(o.fold));
    if (result.top_level) result.top_level->fold_scores.push_back(std::move(o.top_scores));
  }
  result.trials = InDatasetOrder(std::move(all));
  result.overall = ScoreSegmentation(result.trials, result.vocabulary);
  if (result.top_level) {
    result.top_level->trials = InDatasetOrder(std::move(top));
    result.top_level->overall =
        ScoreSegmentation(result.top_level->trials, result.top_level->vocabulary);
  }
}

namespace {

// Whether each true class was trained on (not held out) in its fold.
std::vector<bool> KnownMask(const ClassificationFold& f) {
  std::vector<bool> known;
  for (int32_t c : f.truth) {
    const auto& held = f.open_set->unknown_classes;
    known.push_back(std::find(held.begin(), held.end(), c) == held.end());
  }
  return known;
}

}  // namespace

void CombineFolds(std::vector<ClassificationFold> folds, ClassificationResult& result) {
  std::vector<int32_t> all_truth, all_predicted;
  std::vector<bool> all_known;
  std::vector<OpenSetAnswer> all_answers;
  for (ClassificationFold& f : folds) {
    f.scores = ScoreClassification(f.truth, f.predicted, result.vocabulary);
    all_truth.insert(all_truth.end(), f.truth.begin(), f.truth.end());
    all_predicted.insert(all_predicted.end(), f.predicted.begin(), f.predicted.end());
    if (result.open_set) {
      if (!f.open_set) {
        throw InvalidArgument(fmt::format("fold {}: expected open-set answers in an open-set run",
                                          QuoteFound(f.name)));
      }
      // Each method's score is relative to its fold's own threshold, which
      // is therefore 0 for every fold and for the pooled answers.
      const std::vector<bool> known = KnownMask(f);
      f.open_set->scores = ScoreOpenSet(f.truth, known, f.open_set->answers, 0.0);
      all_known.insert(all_known.end(), known.begin(), known.end());
      all_answers.insert(all_answers.end(), f.open_set->answers.begin(), f.open_set->answers.end());
    }
    result.folds.push_back(std::move(f));
  }
  result.overall = ScoreClassification(all_truth, all_predicted, result.vocabulary);
  if (result.open_set) {
    result.open_set->overall = ScoreOpenSet(all_truth, all_known, all_answers, 0.0);
  }
}

Fold SplitFold(const Dataset& dataset) {
  Fold fold;
  fold.name = "split";
  for (size_t i = 0; i < dataset.size(); ++i) {
    const std::string* split = dataset[i].FindMetadata("split");
    if (split == nullptr) {
      throw InvalidArgument(fmt::format(
          "protocol split: demonstration \"{}\": expected metadata \"split\" (train or test), "
          "found none",
          dataset[i].id));
    }
    if (*split == "train") {
      fold.train.push_back(i);
    } else if (*split == "test") {
      fold.test.push_back(i);
    } else {
      throw InvalidArgument(
          fmt::format("protocol split: demonstration \"{}\": expected split train or test, "
                      "found {}",
                      dataset[i].id, QuoteFound(*split)));
    }
  }
  if (fold.train.empty() || fold.test.empty()) {
    throw InvalidArgument(
        fmt::format("protocol split: expected training and test series, found {} and {}",
                    fold.train.size(), fold.test.size()));
  }
  return fold;
}

namespace {

constexpr std::string_view kKfold = "kfold:";

// The folds of a protocol whose name has been checked.
std::vector<Fold> Folds(const Dataset& dataset, std::string_view protocol,
                        const FoldOptions& options) {
  if (protocol == "split") return {SplitFold(dataset)};
  return MakeFolds(dataset, protocol, options);
}

// What keeps `dataset` from being split by `protocol` (the message of the
// check that refused it), or an empty string. The requirements live in the
// fold builders (MakeFolds, SplitFold); trying them keeps them in one place.
std::string Shortfall(const Dataset& dataset, std::string_view protocol,
                      const FoldOptions& options) {
  try {
    Folds(dataset, protocol, options);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return {};
}

}  // namespace

std::vector<std::string> ApplicableProtocols(const Dataset& dataset,
                                             std::span<const std::string> supported) {
  std::vector<std::string> out;
  for (const std::string& p : supported) {
    if (p.starts_with(kKfold)) {
      if (Shortfall(dataset, "kfold:2", {}).empty()) {
        out.push_back(fmt::format("kfold:K (K <= {})", dataset.size()));
      }
    } else if (Shortfall(dataset, p, {}).empty()) {
      out.push_back(p);
    }
  }
  return out;
}

std::vector<Fold> ProtocolFolds(const Dataset& dataset, std::string_view protocol,
                                std::span<const std::string> supported,
                                const FoldOptions& options) {
  const bool kfold = protocol.starts_with(kKfold);
  const bool known = std::any_of(supported.begin(), supported.end(), [&](const std::string& p) {
    return kfold ? p.starts_with(kKfold) : p == protocol;
  });
  if (!known) {
    throw InvalidArgument(fmt::format("protocol {}: expected one of {}", QuoteFound(protocol),
                                      fmt::join(supported, ", ")));
  }
  if (kfold) {
    const std::string_view k_text = protocol.substr(kKfold.size());
    int64_t k = 0;
    const auto [end, ec] = std::from_chars(k_text.data(), k_text.data() + k_text.size(), k);
    if (ec != std::errc() || end != k_text.data() + k_text.size() || k < 2) {
      throw InvalidArgument(fmt::format("protocol {}: expected kfold:K with an integer K >= 2",
                                        QuoteFound(protocol)));
    }
  }
  const std::string lacks = Shortfall(dataset, protocol, options);
  if (lacks.empty()) return Folds(dataset, protocol, options);
  const std::vector<std::string> usable = ApplicableProtocols(dataset, supported);
  ThrowInputError(
      {.file = fmt::format("dataset {}", QuoteFound(dataset.name()))},
      fmt::format("protocol {} cannot split this dataset ({}); {}", protocol, lacks,
                  usable.empty() ? fmt::format("none of {} can either", fmt::join(supported, ", "))
                                 : fmt::format("protocols that can: {}", fmt::join(usable, ", "))));
}

size_t FoldBlockBegin(size_t folds, int rank, int ranks) {
  return folds * static_cast<size_t>(rank) / static_cast<size_t>(ranks);
}

std::string PackFoldBytes(const std::vector<std::string>& parts) {
  std::string out;
  for (const std::string& p : parts) {
    const auto n = static_cast<uint64_t>(p.size());
    out.append(reinterpret_cast<const char*>(&n), sizeof n);
    out += p;
  }
  return out;
}

std::vector<std::string> UnpackFoldBytes(std::string_view bytes) {
  std::vector<std::string> parts;
  while (!bytes.empty()) {
    uint64_t n = 0;
    if (bytes.size() < sizeof n) break;
    std::memcpy(&n, bytes.data(), sizeof n);
    bytes.remove_prefix(sizeof n);
    if (n > bytes.size()) break;
    parts.emplace_back(bytes.substr(0, n));
    bytes.remove_prefix(n);
  }
  if (!bytes.empty()) {
    throw Error(
        "the fold outcomes received from another process are truncated (every rank must "
        "run the same build and command)");
  }
  return parts;
}

}  // namespace apprentice::eval
