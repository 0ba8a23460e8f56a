// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Live recognition from raw frames (issue 19's server sessions): the
/// recogniser's fitted feature pipeline run one frame at a time
/// (features::StreamingPipeline), the temporal context stacked as soon as its
/// look-ahead has arrived, then SvmHmmStream (the SVM and a fixed-lag Viterbi).
/// The labels of a whole recording equal SvmHmmRecognizer::Recognize's
/// (Viterbi labels) bit for bit when lag >= its length and `input_rate_hz` is
/// the recording's rate.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "apprentice/recognition/svm_hmm_recognizer.h"

namespace apprentice::recognition {

class SvmHmmInputStream {
 public:
  /// `input_rate_hz`: the stream's sample rate (unset for timestamped frames), as
  /// features::StreamingPipeline takes it.
  /// @throws InvalidArgument for a feature-level recogniser (no pipeline), a
  ///   per-trial normalisation (it needs the whole trial), a pipeline that does
  ///   not stream or does not keep the frame rate, or lag < 0.
  SvmHmmInputStream(const SvmHmmRecognizer& recognizer, int64_t lag,
                    std::optional<double> input_rate_hz = std::nullopt);
  ~SvmHmmInputStream();
  SvmHmmInputStream(SvmHmmInputStream&&) noexcept;
  SvmHmmInputStream& operator=(SvmHmmInputStream&&) noexcept;

  /// One input frame (num_input_channels() values of the pipeline's input
  /// channels) taken at `time` (seconds, after the previous frame's): the
  /// labels it decides, oldest first (those of frames decided().. on).
  /// @throws InvalidArgument on a wrong size, a non-finite value or time, or a
  ///   time not after the previous frame's; the stream is then unchanged.
  std::vector<int32_t> Push(double time, std::span<const double> frame);
  /// Ends the recording: the labels of its frames not yet decided. Resets.
  /// @throws InvalidArgument if no frame arrived or the recording is too short
  ///   for a step of the pipeline (the stream is reset).
  std::vector<int32_t> Finish();
  void Reset();

  /// Frames between an input frame and its label: the pipeline's latency, the
  /// largest context offset and the lag.
  int64_t latency() const;
  int64_t decided() const;  ///< Labels returned since the last Finish / Reset.
  Eigen::Index num_input_channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apprentice::recognition
