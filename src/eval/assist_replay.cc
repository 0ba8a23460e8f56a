// SPDX-License-Identifier: Apache-2.0
#include "apprentice/eval/assist_replay.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "apprentice/core/error.h"
#include "apprentice/core/glob.h"
#include "apprentice/eval/segmentation_metrics.h"
#include "apprentice/io/csv.h"
#include "apprentice/signal/resample.h"

namespace apprentice::eval {
namespace {

// `frames` (T x K) with `names` as a series of `source`'s times.
TimeSeries Like(const TimeSeries& source, FrameMatrix frames,
                const std::vector<std::string>& names) {
  std::vector<Channel> channels;
  for (const auto& n : names) channels.push_back({.name = n});
  if (source.rate_hz()) {
    return TimeSeries::WithRate(std::move(frames), std::move(channels), *source.rate_hz(),
                                source.start_time());
  }
  return TimeSeries::WithTimestamps(std::move(frames), std::move(channels), source.timestamps());
}

}  // namespace

std::vector<std::string> MatchChannels(const Dataset& dataset, std::span<const std::string> globs) {
  if (dataset.streams().empty()) throw InvalidArgument("dataset: expected a stream, found none");
  const auto& all = dataset.streams().front().channels;
  std::vector<std::string> out;
  for (const auto& c : all) {
    if (globs.empty() || std::any_of(globs.begin(), globs.end(),
                                     [&](const std::string& g) { return MatchGlob(g, c.name); })) {
      out.push_back(c.name);
    }
  }
  for (const auto& g : globs) {
    if (std::none_of(all.begin(), all.end(),
                     [&](const Channel& c) { return MatchGlob(g, c.name); })) {
      throw InvalidArgument(fmt::format("--channels: \"{}\" matches no channel of stream {}", g,
                                        dataset.streams().front().name));
    }
  }
  return out;
}

std::vector<AssistRecording> AssistRecordings(const Dataset& dataset,
                                              std::span<const std::string> channels, double rate_hz,
                                              const std::string& level,
                                              std::span<const size_t> indices) {
  std::vector<size_t> which(indices.begin(), indices.end());
  if (which.empty()) {
    for (size_t i = 0; i < dataset.size(); ++i) which.push_back(i);
  }
  if (!level.empty()) dataset.vocabulary(level);  // names the levels there are
  std::vector<AssistRecording> out;
  for (const size_t i : which) {
    const Demonstration& d = dataset[i];
    const TimeSeries& s = d.primary_stream();
    FrameMatrix x(s.num_frames(), static_cast<Eigen::Index>(channels.size()));
    for (size_t k = 0; k < channels.size(); ++k) {
      x.col(static_cast<Eigen::Index>(k)) = s.frames().col(s.ChannelIndex(channels[k]));
    }
    if (!x.allFinite()) {
      throw InvalidArgument(fmt::format(
          "recording {}: expected finite values in the chosen channels, found a missing value",
          d.id));
    }
    AssistRecording r{.id = d.id};
    std::optional<TimeSeries> labels;
    if (!level.empty()) {
      const LabelTrack* track = d.FindLabels(level);
      FrameMatrix ids(s.num_frames(), 1);
      for (int64_t t = 0; t < s.num_frames(); ++t) {
        ids(t, 0) = track == nullptr ? kUnlabelled : (*track)[t];
      }
      labels = Like(s, std::move(ids), {"label"});
    }
    if (rate_hz > 0) {
      const TimeSeries resampled = signal::ResampleToRate(
          Like(s, std::move(x), {channels.begin(), channels.end()}), {.rate_hz = rate_hz});
      r.frames = resampled.frames();
      if (labels) {
        *labels = signal::ResampleToRate(
            *labels, {.rate_hz = rate_hz, .method = signal::Interpolation::kPrevious});
      }
      r.rate_hz = rate_hz;
    } else {
      if (!s.rate_hz()) {
        throw InvalidArgument(fmt::format(
            "recording {}: expected a uniformly sampled stream without --rate, found timestamps",
            d.id));
      }
      r.frames = std::move(x);
      r.rate_hz = *s.rate_hz();
    }
    if (labels) {
      std::vector<int32_t> ids(static_cast<size_t>(labels->num_frames()));
      for (int64_t t = 0; t < labels->num_frames(); ++t) {
        ids[static_cast<size_t>(t)] = static_cast<int32_t>(labels->frames()(t, 0));
      }
      r.labels = LabelTrack(std::move(ids));
    }
    out.push_back(std::move(r));
  }
  return out;
}

Eigen::VectorXd ChannelScale(std::span<const AssistRecording> recordings) {
  if (recordings.empty()) throw InvalidArgument("recordings: expected at least one, found none");
  const Eigen::Index d = recordings.front().frames.cols();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(d), sq = Eigen::VectorXd::Zero(d);
  double n = 0;
  // Two passes (mean, then squared deviations): no cancellation for data
  // far from 0 (positions in mm around 1000).
  for (const auto& r : recordings) {
    sum += r.frames.colwise().sum().transpose();
    n += static_cast<double>(r.frames.rows());
  }
  if (n < 1) throw InvalidArgument("recordings: expected at least one frame, found none");
  const Eigen::VectorXd mean = sum / n;
  for (const auto& r : recordings) {
    sq += (r.frames.rowwise() - mean.transpose())
              .array()
              .square()
              .colwise()
              .sum()
              .matrix()
              .transpose();
  }
  Eigen::VectorXd scale = (sq / n).cwiseSqrt();
  const double floor = std::max(1e-12, 1e-9 * scale.maxCoeff());
  return scale.cwiseMax(floor);
}

void SetSeedTwist(assist::PredictOptions& options, std::span<const std::string> channels,
                  double rate_hz) {
  std::vector<Eigen::Index> differenced, direct;
  // "pos_x" or "<arm>_pos_x" (the ICSC importer's names for one or two arms).
  const auto named = [](const std::string& c, const std::string& kind) {
    return c.starts_with(kind) || c.find("_" + kind) != std::string::npos;
  };
  for (size_t k = 0; k < channels.size(); ++k) {
    if (named(channels[k], "pos_")) differenced.push_back(static_cast<Eigen::Index>(k));
    if (named(channels[k], "ang_vel_")) direct.push_back(static_cast<Eigen::Index>(k));
  }
  if (differenced.empty()) return;
  if (!direct.empty() && !(std::isfinite(rate_hz) && rate_hz > 0)) {
    throw InvalidArgument(fmt::format(
        "twist: expected a finite rate > 0 Hz for the ang_vel_* channels, found {}", rate_hz));
  }
  options.twist_dimensions = std::move(differenced);
  options.twist_source = assist::TwistSource::kDifferenced;
  options.direct_twist_dimensions = std::move(direct);
  options.direct_twist_scale = options.direct_twist_dimensions.empty() ? 1.0 : 1.0 / rate_hz;
}

void LearnRecordings(assist::OnlineLearner& learner, std::span<const AssistRecording> recordings) {
  for (const auto& r : recordings) {
    for (Eigen::Index t = 0; t < r.frames.rows(); ++t) learner.Push(r.frames.row(t).transpose());
    learner.Flush();
  }
}

ReplayedRecording Replay(assist::OnlineLearner& learner, const AssistRecording& recording) {
  const Eigen::Index rows = recording.frames.rows(), d = recording.frames.cols();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ReplayedRecording out{.id = recording.id,
                        .node = std::vector<int32_t>(static_cast<size_t>(rows), -1),
                        .state = std::vector<int32_t>(static_cast<size_t>(rows), -1),
                        .part = std::vector<int32_t>(static_cast<size_t>(rows), -1),
                        .mean = FrameMatrix::Constant(rows, d, nan),
                        .variance = FrameMatrix::Constant(rows, d, nan)};
  for (Eigen::Index t = 0; t < rows; ++t) {
    const assist::LearnerUpdate u = learner.Push(recording.frames.row(t).transpose());
    const auto k = static_cast<size_t>(t);
    out.node[k] = u.current;
    if (u.closed) out.segments.push_back(*u.closed);
    if (u.prediction) {
      out.state[k] = u.prediction->state;
      out.part[k] = u.prediction->primitive;
      out.mean.row(t) = u.prediction->mean.transpose();
      out.variance.row(t) = u.prediction->covariance.diagonal().transpose();
    }
  }
  if (auto last = learner.Flush()) out.segments.push_back(*last);
  return out;
}

std::string FormatReplayCsv(const ReplayedRecording& replayed,
                            std::span<const std::string> channels, double rate_hz) {
  const auto rows = static_cast<Eigen::Index>(replayed.node.size());
  const auto d = static_cast<Eigen::Index>(channels.size());
  FrameMatrix x(rows, 3 + 2 * d);
  for (Eigen::Index t = 0; t < rows; ++t) {
    const auto k = static_cast<size_t>(t);
    x(t, 0) = replayed.node[k];
    x(t, 1) = replayed.state[k];
    x(t, 2) = replayed.part[k];
  }
  x.middleCols(3, d) = replayed.mean;
  x.rightCols(d) = replayed.variance;
  std::vector<Channel> names = {{.name = "node"}, {.name = "state"}, {.name = "part"}};
  for (const auto& c : channels) names.push_back({.name = "mean_" + c});
  for (const auto& c : channels) names.push_back({.name = "var_" + c});
  return io::FormatTimeSeriesCsv(TimeSeries::WithRate(std::move(x), std::move(names), rate_hz));
}

std::string FormatSegmentsCsv(const ReplayedRecording& replayed) {
  std::string out = "start,end,node\n";
  for (const auto& s : replayed.segments) out += fmt::format("{},{},{}\n", s.start, s.end, s.node);
  return out;
}

std::vector<ChannelGroup> ChannelGroups(std::span<const std::string> channels) {
  std::vector<ChannelGroup> groups;
  for (size_t k = 0; k < channels.size(); ++k) {
    const auto cut = channels[k].rfind('_');
    const std::string name = cut == std::string::npos ? channels[k] : channels[k].substr(0, cut);
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const ChannelGroup& g) { return g.name == name; });
    if (it == groups.end()) it = groups.insert(groups.end(), {.name = name});
    it->channels.push_back(static_cast<Eigen::Index>(k));
  }
  return groups;
}

AssistScores ScoreReplays(std::span<const ReplayedRecording> replayed,
                          std::span<const AssistRecording> recordings,
                          const LabelVocabulary& vocabulary, int64_t horizon_frames,
                          std::span<const ChannelGroup> groups) {
  if (replayed.size() != recordings.size()) {
    throw InvalidArgument(fmt::format("replayed: expected {} recordings, found {}",
                                      recordings.size(), replayed.size()));
  }
  AssistScores s;
  // Votes: node -> label -> frames.
  std::map<int32_t, std::map<int32_t, int64_t>> votes;
  for (size_t i = 0; i < replayed.size(); ++i) {
    const auto& r = recordings[i];
    if (!r.labels || r.labels->num_frames() != static_cast<int64_t>(replayed[i].node.size())) {
      throw InvalidArgument(fmt::format("recording {}: expected labels for every frame", r.id));
    }
    for (size_t t = 0; t < replayed[i].node.size(); ++t) {
      const int32_t label = (*r.labels)[static_cast<int64_t>(t)];
      ++s.frames;
      if (label == kUnlabelled) continue;
      ++s.labelled_frames;
      if (replayed[i].node[t] >= 0) ++votes[replayed[i].node[t]][label];
    }
  }
  std::map<int32_t, int32_t> map;
  for (const auto& [node, counts] : votes) {
    int32_t best = kUnlabelled;
    int64_t most = 0;
    for (const auto& [label, count] : counts) {
      if (count > most) most = count, best = label;
    }
    map[node] = best;
    s.mapping.emplace_back(node, best);
  }
  std::vector<TrialPrediction> trials;
  for (size_t i = 0; i < replayed.size(); ++i) {
    std::vector<int32_t> predicted;
    for (const int32_t node : replayed[i].node) {
      const auto it = map.find(node);
      predicted.push_back(it == map.end() ? kUnlabelled : it->second);
    }
    trials.push_back({.id = replayed[i].id,
                      .truth = *recordings[i].labels,
                      .predicted = LabelTrack(std::move(predicted))});
  }
  const SegmentationScores scores = ScoreSegmentation(trials, vocabulary);
  s.frame_accuracy = scores.frame_accuracy;
  s.edit_score = scores.edit_score;
  s.true_segments = scores.true_segments;
  s.predicted_segments = scores.predicted_segments;

  std::vector<double> sq(groups.size(), 0.0), hold(groups.size(), 0.0);
  std::vector<int64_t> count(groups.size(), 0);
  for (size_t i = 0; i < replayed.size(); ++i) {
    const FrameMatrix& x = recordings[i].frames;
    for (Eigen::Index t = 0; t + horizon_frames < x.rows(); ++t) {
      if (!std::isfinite(replayed[i].mean(t, 0))) continue;
      ++s.predicted_frames;
      for (size_t g = 0; g < groups.size(); ++g) {
        for (const Eigen::Index c : groups[g].channels) {
          const double e = replayed[i].mean(t, c) - x(t + horizon_frames, c);
          const double h = x(t, c) - x(t + horizon_frames, c);
          sq[g] += e * e;
          hold[g] += h * h;
          ++count[g];
        }
      }
    }
  }
  for (size_t g = 0; g < groups.size(); ++g) {
    const double n = static_cast<double>(count[g]);
    s.rmse.push_back(count[g] == 0 ? std::numeric_limits<double>::quiet_NaN()
                                   : std::sqrt(sq[g] / n));
    s.rmse_hold.push_back(count[g] == 0 ? std::numeric_limits<double>::quiet_NaN()
                                        : std::sqrt(hold[g] / n));
  }
  return s;
}

}  // namespace apprentice::eval
