// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// A collection of demonstrations with shared channel definitions and label
/// vocabularies, filters, evaluation splits and a summary.

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/demonstration.h"

namespace apprentice {

/// The declared layout of one named stream, shared by every demonstration.
struct StreamDefinition {
  std::string name;
  std::vector<Channel> channels;  ///< Without the time column.
  std::optional<double> rate_hz;  ///< Declared rate for CSVs without a `time` column.

  friend bool operator==(const StreamDefinition&, const StreamDefinition&) = default;
};

/// Which demonstrations to keep; every set criterion must hold.
struct DemonstrationFilter {
  std::optional<std::string> subject;
  /// metadata[key] == value for every pair.
  std::vector<std::pair<std::string, std::string>> metadata;
  /// At least one frame carries this label at this level: {level, label}.
  std::optional<std::pair<std::string, std::string>> has_label;
};

/// One fold of an evaluation protocol: indices into the dataset.
struct Fold {
  std::string name;  ///< "fold 3", "subject B", "trial 2".
  std::vector<size_t> train;
  std::vector<size_t> test;
};

/// Options of MakeFolds.
struct FoldOptions {
  uint64_t seed = 0;  ///< For kfold's shuffle.
  /// kfold:K stratifies by this metadata key when demonstrations carry it;
  /// empty = no stratification.
  std::string stratify_by = "class";
};

/// Label statistics of one label at one level.
struct LabelSummary {
  std::string label;
  int64_t segments = 0;  ///< Maximal runs of the label.
  int64_t frames = 0;
  double seconds = 0.0;
};

/// Statistics of one label level.
struct LevelSummary {
  std::string level;
  int64_t labelled_frames = 0;
  int64_t unlabelled_frames = 0;
  std::vector<LabelSummary> labels;  ///< In vocabulary order.
};

/// What `apprentice dataset check` prints.
struct DatasetSummary {
  std::string name;
  int64_t demonstrations = 0;
  int64_t subjects = 0;
  int64_t frames = 0;          ///< Primary-stream frames, summed.
  double duration_s = 0.0;     ///< Primary-stream durations, summed.
  int64_t missing_values = 0;  ///< NaN values over all streams.
  std::vector<StreamDefinition> streams;
  std::vector<LevelSummary> levels;
};

/// An immutable, validated collection of demonstrations.
///
/// @code
///   Dataset d = io::LoadDataset("recordings/");
///   auto folds = MakeFolds(d, "louo");          // one fold per subject
///   auto pours = d.Filter({.metadata = {{"operation", "pour"}}});
/// @endcode
/// @throws InvalidArgument from the constructor unless: ids are unique and
///   non-empty; every demonstration has the declared streams in the declared
///   order with the declared channels; label tracks are as long as the
///   primary stream and their ids are inside the level's vocabulary.
class Dataset {
 public:
  Dataset() = default;
  Dataset(std::string name, std::vector<StreamDefinition> streams,
          std::map<std::string, LabelVocabulary> vocabularies,
          std::vector<Demonstration> demonstrations);

  const std::string& name() const { return name_; }
  size_t size() const { return demonstrations_.size(); }
  const Demonstration& operator[](size_t i) const { return demonstrations_[i]; }
  const std::vector<Demonstration>& demonstrations() const { return demonstrations_; }
  const std::vector<StreamDefinition>& streams() const { return streams_; }
  const std::map<std::string, LabelVocabulary>& vocabularies() const { return vocabularies_; }
  /// @throws InvalidArgument naming the known levels if `level` is absent.
  const LabelVocabulary& vocabulary(const std::string& level) const;

  /// Index of the demonstration `id`, or nullopt.
  std::optional<size_t> Find(std::string_view id) const;
  /// Sorted distinct non-empty subjects.
  std::vector<std::string> subjects() const;
  /// Indices of the demonstrations that pass `filter`, in dataset order.
  std::vector<size_t> Filter(const DemonstrationFilter& filter) const;
  /// A dataset of the given demonstrations (same definitions and vocabularies).
  Dataset Subset(std::span<const size_t> indices) const;

 private:
  std::string name_;
  std::vector<StreamDefinition> streams_;
  std::map<std::string, LabelVocabulary> vocabularies_;
  std::vector<Demonstration> demonstrations_;
  std::map<std::string, size_t, std::less<>> index_;
};

/// Splits `dataset` for evaluation by a protocol named as the field names it:
/// - `kfold:K` -- K folds, shuffled with `options.seed`, stratified by
///   metadata `options.stratify_by` where present;
/// - `louo` -- leave one user (subject) out: one fold per subject;
/// - `loso` -- leave one supertrial out: one fold per trial index, all trials
///   with that index held out together (JIGSAWS).
/// Every demonstration is in exactly one test set. The result depends only on
/// the dataset, the protocol and the seed (own Fisher-Yates over
/// std::mt19937_64, not std::shuffle, whose algorithm differs between
/// standard libraries).
/// @throws InvalidArgument for an unknown protocol, K < 2, K > size(), louo
///   with a demonstration lacking a subject, loso lacking a trial, or fewer
///   than two groups.
std::vector<Fold> MakeFolds(const Dataset& dataset, std::string_view protocol,
                            const FoldOptions& options = {});

/// Counts for `apprentice dataset check`.
DatasetSummary Summarize(const Dataset& dataset);

}  // namespace apprentice
