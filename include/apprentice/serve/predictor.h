// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seed 004 sessions of `apprentice serve` (docs/serve.md section 8), without
/// any I/O: the "primitive-tree" model files of the models DIR, each loaded
/// once and shared read-only, and a session that runs its own
/// assist::OnlineLearner (recognition only, as `apprentice assist live`
/// without --learn) over a copy of the file's tree, one `prediction` message
/// per frame.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/assist/online_learner.h"
#include "apprentice/io/primitive_tree_file.h"
#include "apprentice/serve/protocol.h"

namespace apprentice::serve {

/// One predictor: NAME is its file's name without ".json".
struct PredictorModel {
  std::string name;
  std::string file;
  io::PrimitiveTreeModel model;
};

/// The predictors of a models DIR: every regular file DIR/NAME.json (not in
/// subfolders) whose model kind is "primitive-tree". Other JSON files are
/// not predictors and are skipped; a primitive-tree file that does not read
/// is kept as an error for the session that asks for it.
class PredictorRegistry {
 public:
  /// @throws IoError when `root` cannot be listed.
  explicit PredictorRegistry(const std::string& root);
  /// @throws InvalidArgument naming the predictors served, or the file's
  ///   read error.
  std::shared_ptr<const PredictorModel> Find(std::string_view name) const;
  std::vector<std::string> names() const;
  /// The primitive-tree files that do not read, each with its error.
  const std::map<std::string, std::string, std::less<>>& errors() const { return errors_; }

 private:
  std::map<std::string, std::shared_ptr<const PredictorModel>, std::less<>> models_;
  std::map<std::string, std::string, std::less<>> errors_;
};

/// A predictor session. Not thread-safe: one thread (or strand) at a time.
class PredictorSession {
 public:
  PredictorSession(std::string id, std::shared_ptr<const PredictorModel> model);

  const std::string& id() const { return id_; }
  const PredictorModel& model() const { return *model_; }
  size_t channels() const { return model_->model.channels.size(); }

  /// Recognises and predicts on one frame (message `line`) and appends its
  /// `prediction` message to `out`. A frame whose time does not increase, or
  /// that the learner refuses, appends one error message, changes nothing
  /// and returns false.
  bool Push(const AssistFrame& frame, int64_t line, std::vector<std::string>& out);
  int64_t frames() const { return frames_; }

 private:
  std::string id_;
  std::shared_ptr<const PredictorModel> model_;
  std::unique_ptr<assist::OnlineLearner> learner_;
  int64_t frames_ = 0;
  double last_time_ = 0;
};

}  // namespace apprentice::serve
