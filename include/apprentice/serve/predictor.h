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
#include <memory>
#include <string>
#include <vector>

#include "apprentice/assist/online_learner.h"
#include "apprentice/io/primitive_tree_file.h"
#include "apprentice/serve/model_files.h"
#include "apprentice/serve/protocol.h"

namespace apprentice::serve {

/// One predictor: NAME is its file's name without ".json".
struct PredictorModel {
  std::string name;
  std::string file;
  io::PrimitiveTreeModel model;
};

/// The predictors of a models DIR: its "primitive-tree" model files
/// (model_files.h).
class PredictorRegistry : public ModelFiles<PredictorModel> {
 public:
  /// @throws IoError when `root` cannot be listed.
  explicit PredictorRegistry(const std::string& root);
};

/// A session fed assist frames (protocol.h ParseAssistMessage): a predictor's
/// or a recogniser's. Not thread-safe: one thread (or strand) at a time.
class FrameSession {
 public:
  virtual ~FrameSession() = default;
  virtual const std::string& id() const = 0;
  /// The input channels' names, in frame order.
  virtual const std::vector<std::string>& channel_names() const = 0;
  size_t channels() const { return channel_names().size(); }
  /// Runs one frame (message `line`) and appends its messages to `out`. A
  /// frame refused appends one error message, changes nothing and returns
  /// false.
  virtual bool Push(const AssistFrame& frame, int64_t line, std::vector<std::string>& out) = 0;
  /// Appends the messages of the stream's end to `out` (before the end).
  virtual void Finish(std::vector<std::string>& out) = 0;
  virtual int64_t frames() const = 0;

 protected:
  /// False (with one error message appended) for a frame of the wrong
  /// channel count or, after the first frame, a time not after `last_time`.
  bool Accepts(const AssistFrame& frame, double last_time, int64_t line,
               std::vector<std::string>& out) const;
};

/// A predictor session. Not thread-safe: one thread (or strand) at a time.
class PredictorSession : public FrameSession {
 public:
  PredictorSession(std::string id, std::shared_ptr<const PredictorModel> model);

  const std::string& id() const override { return id_; }
  const PredictorModel& model() const { return *model_; }
  const std::vector<std::string>& channel_names() const override { return model_->model.channels; }

  /// Recognises and predicts on one frame (message `line`) and appends its
  /// `prediction` message to `out`. A frame whose time does not increase, or
  /// that the learner refuses, appends one error message, changes nothing
  /// and returns false.
  bool Push(const AssistFrame& frame, int64_t line, std::vector<std::string>& out) override;
  /// A predictor session has nothing more to say at its end.
  void Finish(std::vector<std::string>& /*out*/) override {}
  int64_t frames() const override { return frames_; }

 private:
  std::string id_;
  std::shared_ptr<const PredictorModel> model_;
  std::unique_ptr<assist::OnlineLearner> learner_;
  int64_t frames_ = 0;
  double last_time_ = 0;
};

}  // namespace apprentice::serve
