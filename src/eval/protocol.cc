// SPDX-License-Identifier: Apache-2.0
#include "apprentice/eval/protocol.h"

#include <algorithm>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::eval {

void CombineFolds(std::vector<SegmentationFoldOutcome> outcomes, SegmentationResult& result) {
  std::vector<std::pair<size_t, TrialPrediction>> all;
  for (SegmentationFoldOutcome& o : outcomes) {
    for (auto& p : o.predictions) all.push_back(std::move(p));
    result.folds.push_back(std::move(o.fold));
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& p : all) result.trials.push_back(std::move(p.second));
  result.overall = ScoreSegmentation(result.trials, result.vocabulary);
}

void CombineFolds(std::vector<ClassificationFold> folds, ClassificationResult& result) {
  std::vector<int32_t> all_truth, all_predicted;
  for (ClassificationFold& f : folds) {
    f.scores = ScoreClassification(f.truth, f.predicted, result.vocabulary);
    all_truth.insert(all_truth.end(), f.truth.begin(), f.truth.end());
    all_predicted.insert(all_predicted.end(), f.predicted.begin(), f.predicted.end());
    result.folds.push_back(std::move(f));
  }
  result.overall = ScoreClassification(all_truth, all_predicted, result.vocabulary);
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

}  // namespace apprentice::eval
