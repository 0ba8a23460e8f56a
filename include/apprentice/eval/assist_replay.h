// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// Seed 004's online learner over a dataset (`apprentice assist learn` and
/// `assist predict`, docs/assist.md "Learning from and replaying a dataset"):
/// the recordings' frames by channel name at a common rate, the per-channel
/// scale, learning in sequence, the replay of a recording with its per-frame
/// node, state and prediction, and the scores against a label level
/// (frame accuracy after a majority mapping of nodes to labels, edit score,
/// the prediction error at the horizon per channel group).

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apprentice/assist/online_learner.h"
#include "apprentice/core/dataset.h"
#include "apprentice/core/labels.h"
#include "apprentice/core/time_series.h"

namespace apprentice::eval {

/// One recording as the learner sees it.
struct AssistRecording {
  std::string id;
  FrameMatrix frames;  ///< T x D, the channels in order.
  double rate_hz = 0;
  /// The label level's track resampled to the frames (zero-order hold), if a
  /// level was asked for.
  std::optional<LabelTrack> labels;
};

/// The channels of the primary stream matching any of `globs` (core/glob.h),
/// in stream order; every channel when `globs` is empty.
/// @throws InvalidArgument naming a glob that matches nothing.
std::vector<std::string> MatchChannels(const Dataset& dataset, std::span<const std::string> globs);

/// The recordings `indices` of `dataset` (all when empty), the primary
/// stream's `channels`, resampled linearly to `rate_hz` (0: each keeps its
/// own rate, which must then be uniform), with `level`'s labels (empty: none).
/// @throws InvalidArgument for an unknown channel or level, a recording
///   without a rate when rate_hz is 0, or one with missing (NaN) values.
std::vector<AssistRecording> AssistRecordings(const Dataset& dataset,
                                              std::span<const std::string> channels, double rate_hz,
                                              const std::string& level,
                                              std::span<const size_t> indices = {});

/// The learner's scale: each channel's standard deviation over every frame of
/// every recording (population), floored at 1e-9 times the largest and at
/// 1e-12, so that data in any units need no tuning.
Eigen::VectorXd ChannelScale(std::span<const AssistRecording> recordings);

/// Seed 004's twist (section IV) by channel name: the channels named pos_*
/// or *_pos_* differenced (the linear velocity), ang_vel_* or *_ang_vel_* direct, per frame
/// at `rate_hz` (the angular velocity). With no pos_* channel the options are
/// left as they are (the twist of all channels, differenced).
/// @throws InvalidArgument for a rate not finite or <= 0 when an ang_vel_*
///   channel is chosen.
void SetSeedTwist(assist::PredictOptions& options, std::span<const std::string> channels,
                  double rate_hz);

/// Pushes every frame of every recording in order, Flush after each.
void LearnRecordings(assist::OnlineLearner& learner, std::span<const AssistRecording> recordings);

/// A recording replayed through a learner.
struct ReplayedRecording {
  std::string id;
  /// Per frame: lambda* (a top-level node, -1: none), the window state s_c
  /// and its part (0 previous, 1 current, 2 next; -1 without a prediction).
  std::vector<int32_t> node, state, part;
  /// Per frame: the predicted mean L frames ahead and its variances (the
  /// covariance's diagonal); NaN rows without a prediction.
  FrameMatrix mean, variance;
  /// The segments closed during the replay (and by the final Flush).
  std::vector<assist::SegmentEvent> segments;
};

/// Pushes every frame of `recording`, then Flush.
ReplayedRecording Replay(assist::OnlineLearner& learner, const AssistRecording& recording);

/// The per-frame CSV of `assist predict` (docs/formats.md, "assist predict
/// output"): io::FormatTimeSeriesCsv of the columns node, state, part,
/// mean_<channel>..., var_<channel>... at `rate_hz` (nan without a prediction).
std::string FormatReplayCsv(const ReplayedRecording& replayed,
                            std::span<const std::string> channels, double rate_hz);
/// The segments CSV: `start,end,node` per closed segment (frames, end exclusive).
std::string FormatSegmentsCsv(const ReplayedRecording& replayed);

/// A channel group: the channels whose name shares the part before its last
/// '_' ("pos_x", "pos_y" -> "pos"; a name without '_' is its own group).
struct ChannelGroup {
  std::string name;
  std::vector<Eigen::Index> channels;
};
std::vector<ChannelGroup> ChannelGroups(std::span<const std::string> channels);

struct AssistScores {
  int64_t frames = 0;
  int64_t labelled_frames = 0;
  /// Majority mapping: node id -> label id (the label most frequent over the
  /// labelled frames the node was lambda* for; ties to the lowest id).
  std::vector<std::pair<int32_t, int32_t>> mapping;
  double frame_accuracy = 0;  ///< ScoreSegmentation of the mapped tracks.
  double edit_score = 0;
  int64_t true_segments = 0, predicted_segments = 0;
  /// Frames whose prediction and frame t + L both exist.
  int64_t predicted_frames = 0;
  /// RMSE of the prediction against frame t + L, per group, in the
  /// channels' units (NaN without a predicted frame).
  std::vector<double> rmse;
  /// The same frames' RMSE of holding the last frame (x_t for x_{t+L}): the
  /// baseline the prediction has to beat.
  std::vector<double> rmse_hold;
};

/// Scores `replayed` (with labels from `recordings`, same order) at the
/// horizon `horizon_frames` (round(PredictOptions::horizon)).
/// @throws InvalidArgument unless every recording has labels and the sizes agree.
AssistScores ScoreReplays(std::span<const ReplayedRecording> replayed,
                          std::span<const AssistRecording> recordings,
                          const LabelVocabulary& vocabulary, int64_t horizon_frames,
                          std::span<const ChannelGroup> groups);

}  // namespace apprentice::eval
