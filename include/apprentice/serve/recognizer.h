// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seed 001 sessions of `apprentice serve` (docs/serve.md section 8), without
/// any I/O: the "svm-hmm-recognizer" model files of the models DIR, each
/// loaded once and shared read-only, and a session that runs its own
/// recognition::SvmHmmInputStream (the recogniser's streamed feature pipeline,
/// context stacking and a fixed-lag Viterbi) on raw frames, one `gesture`
/// message per decided frame.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "apprentice/recognition/svm_hmm_input_stream.h"
#include "apprentice/recognition/svm_hmm_recognizer.h"
#include "apprentice/serve/model_files.h"
#include "apprentice/serve/predictor.h"

namespace apprentice::serve {

/// One recogniser: NAME is its file's name without ".json".
struct RecognizerModel {
  std::string name;
  std::string file;
  recognition::SvmHmmRecognizer recognizer;
  std::vector<std::string> channels;  ///< The pipeline's input channels.
};

/// The recognisers of a models DIR: its "svm-hmm-recognizer" model files
/// (model_files.h). A file whose recogniser cannot run on a live stream (no
/// raw-frame pipeline, or a per-trial normalisation that needs the whole
/// trial) is kept as an error, with SvmHmmInputStream's reason.
class RecognizerRegistry : public ModelFiles<RecognizerModel> {
 public:
  /// @throws IoError when `root` cannot be listed.
  explicit RecognizerRegistry(const std::string& root);
};

/// A recogniser session: frames in (the input channels, seconds that
/// increase), a `gesture` message for every frame the fixed-lag Viterbi
/// decides (`lag` frames of look-ahead, ServerOptions::recognizer_lag), the
/// frames still undecided at the end.
class RecognizerSession : public FrameSession {
 public:
  /// @throws InvalidArgument for lag < 0.
  RecognizerSession(std::string id, std::shared_ptr<const RecognizerModel> model, int64_t lag);

  const std::string& id() const override { return id_; }
  const RecognizerModel& model() const { return *model_; }
  const std::vector<std::string>& channel_names() const override { return model_->channels; }
  bool Push(const AssistFrame& frame, int64_t line, std::vector<std::string>& out) override;
  /// The undecided frames' gestures, or an error message when the stream is
  /// too short for the pipeline.
  void Finish(std::vector<std::string>& out) override;
  int64_t frames() const override { return frames_; }
  int64_t latency() const { return stream_.latency(); }

 private:
  void Decided(const std::vector<int32_t>& labels, std::vector<std::string>& out);

  std::string id_;
  std::shared_ptr<const RecognizerModel> model_;
  recognition::SvmHmmInputStream stream_;
  int64_t frames_ = 0;
  int64_t decided_ = 0;
  double last_time_ = 0;
};

}  // namespace apprentice::serve
