// SPDX-License-Identifier: Apache-2.0
#include "apprentice/imitation/retrieval_eval.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/parallel.h"
#include "apprentice/core/reporter.h"
#include "apprentice/imitation/reproduce.h"

namespace apprentice::imitation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

size_t ModalityIndex(const std::vector<Modality>& modalities, const std::string& name,
                     std::string_view option) {
  for (size_t m = 0; m < modalities.size(); ++m) {
    if (modalities[m].name == name) return m;
  }
  std::string known;
  for (const auto& m : modalities) known += (known.empty() ? "" : ", ") + m.name;
  throw InvalidArgument(
      fmt::format("{} {}: expected one of the modalities ({})", option, name, known));
}

// Squared errors and their count per group, absolute and with the start given.
struct Sums {
  std::vector<double> absolute, start_given, count;
  explicit Sums(size_t groups)
      : absolute(groups, 0.0), start_given(groups, 0.0), count(groups, 0.0) {}
};

// The training statistics of the `to` modality per gesture of one fold, in
// the start-shifted frame of the model (Prepare with shift_start).
struct ToStatistics {
  FrameMatrix mean_course;        // frames x channels: mean of x - x_0
  Eigen::RowVectorXd mean_start;  // mean x_0
};

// What one test demonstration gives.
struct SegmentResult {
  RetrievalSegment segment;
  size_t truth_row = 0;
  // Per method and group: squared error sums (absolute, start given) and counts.
  std::array<Sums, kRetrievalMethods> sums{Sums(0), Sums(0), Sums(0), Sums(0)};
};

// The `to` course retrieved through gesture g's states from the observed
// modality (seed 002 section 5, imitation/reproduce.h Reproduce): the Viterbi
// path of `from`'s marginal HMM, the keypoints with the states' `to` means
// back-projected through `to`'s PCA, the interpolation through them at the
// model's time-normalised frames (the positions Prepare resamples to). The
// course is returned in the shifted frame (the offset Reproduce added, the
// gesture's training mean start, taken off again) with that offset.
std::pair<FrameMatrix, Eigen::RowVectorXd> Retrieve(const ImitationModel& model, size_t g,
                                                    const Demonstration& demo, size_t from,
                                                    size_t to, const ReproduceOptions& options) {
  const Reproduction r = Reproduce(model, demo, g, Subset{1} << from, options);
  std::vector<double> seconds(static_cast<size_t>(model.frames));
  for (Eigen::Index j = 0; j < model.frames; ++j) {
    seconds[static_cast<size_t>(j)] = r.start_seconds + r.duration_seconds *
                                                            static_cast<double>(j) /
                                                            static_cast<double>(model.frames - 1);
  }
  const Eigen::RowVectorXd offset = r.modalities[to].offset;
  FrameMatrix course = EvaluateModality(r, to, seconds, options);
  course.rowwise() -= offset;
  return {std::move(course), offset};
}

void Accumulate(const FrameMatrix& course, const Eigen::RowVectorXd& start,
                const FrameMatrix& truth, const std::vector<std::vector<Eigen::Index>>& groups,
                Sums& sums, double& rmse_absolute, double& rmse_start) {
  const Eigen::RowVectorXd own_start = truth.row(0);
  for (size_t k = 0; k < groups.size(); ++k) {
    for (Eigen::Index c : groups[k]) {
      const auto a = (course.col(c).array() + start(c)) - truth.col(c).array();
      const auto s = (course.col(c).array() + own_start(c)) - truth.col(c).array();
      sums.absolute[k] += a.square().sum();
      sums.start_given[k] += s.square().sum();
      sums.count[k] += static_cast<double>(course.rows());
    }
  }
  // groups[0] is "all".
  rmse_absolute = std::sqrt(sums.absolute[0] / sums.count[0]);
  rmse_start = std::sqrt(sums.start_given[0] / sums.count[0]);
}

RetrievalRmse Finish(const Sums& sums) {
  RetrievalRmse r;
  for (size_t k = 0; k < sums.count.size(); ++k) {
    const bool any = sums.count[k] > 0;
    r.absolute.push_back(any ? std::sqrt(sums.absolute[k] / sums.count[k]) : kNaN);
    r.start_given.push_back(any ? std::sqrt(sums.start_given[k] / sums.count[k]) : kNaN);
  }
  return r;
}

void Add(Sums& into, const Sums& part) {
  for (size_t k = 0; k < into.count.size(); ++k) {
    into.absolute[k] += part.absolute[k];
    into.start_given[k] += part.start_given[k];
    into.count[k] += part.count[k];
  }
}

}  // namespace

std::string_view ToString(RetrievalMethod method) {
  switch (method) {
    case RetrievalMethod::kRetrieveRecognised:
      return "retrieval";
    case RetrievalMethod::kRetrieveTrue:
      return "retrieval-true-gesture";
    case RetrievalMethod::kMeanTrue:
      return "mean-true-gesture";
    case RetrievalMethod::kMeanRecognised:
      return "mean-recognised-gesture";
  }
  return "?";
}

void Validate(const RetrievalEvalOptions& options) {
  Validate(options.fit);
  if (options.from.empty() || options.to.empty()) {
    throw InvalidArgument(
        "retrieval: expected an observed (--from) and a retrieved (--to) modality");
  }
  if (options.from == options.to) {
    throw InvalidArgument(fmt::format(
        "retrieval: --from and --to are both {}, expected two different modalities", options.from));
  }
  if (!options.fit.shift_start) {
    throw InvalidArgument(
        "retrieval: expected shift_start (the retrieved course is placed at the training start)");
  }
  for (const ModalitySpec& g : options.groups) {
    if (g.name == "all") {
      throw InvalidArgument("retrieval: group name all is reserved (every channel of --to)");
    }
  }
}

namespace {

// The modalities, from/to and channel groups of `options` over `streams`;
// fills out's from, to, protocol, to_channels, groups and group_channels.
struct Setup {
  std::vector<Modality> resolved;
  size_t from = 0, to = 0;
  std::vector<std::vector<Eigen::Index>> groups;  // columns of `to`, "all" first
};

Setup Resolve(std::span<const StreamDefinition> streams, std::span<const ModalitySpec> modalities,
              const RetrievalEvalOptions& options, RetrievalEvaluation& out) {
  Validate(options);
  Setup setup;
  setup.resolved = ResolveModalities(streams, modalities);
  const std::vector<Modality>& resolved = setup.resolved;
  Validate(options.fit, resolved);
  setup.from = ModalityIndex(resolved, options.from, "--from");
  const size_t to = setup.to = ModalityIndex(resolved, options.to, "--to");
  out.from = options.from;
  out.to = options.to;
  out.protocol = options.protocol;
  out.to_channels = resolved[to].channels;
  // Channel groups of `to`: "all", then the options', resolved as modalities
  // over a stream of `to`'s channels alone (each glob and '|' alternative
  // matching some channel, no channel in two groups; `to`'s order).
  std::vector<std::vector<Eigen::Index>>& groups = setup.groups;
  groups.resize(1);
  out.groups.push_back("all");
  out.group_channels.push_back(out.to_channels);
  StreamDefinition only_to{.name = options.to};
  for (size_t c = 0; c < out.to_channels.size(); ++c) {
    groups[0].push_back(static_cast<Eigen::Index>(c));
    only_to.channels.push_back({out.to_channels[c], ""});
  }
  if (options.groups.empty()) return setup;
  std::vector<Modality> resolved_groups;
  try {
    resolved_groups = ResolveModalities(std::span(&only_to, 1), options.groups);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(
        fmt::format("--groups over the channels of modality {}: {}", options.to, e.what()));
  }
  for (const Modality& g : resolved_groups) {
    std::vector<Eigen::Index> cols;
    for (const std::string& name : g.channels) {
      const auto at = std::find(out.to_channels.begin(), out.to_channels.end(), name);
      cols.push_back(static_cast<Eigen::Index>(at - out.to_channels.begin()));
    }
    groups.push_back(std::move(cols));
    out.groups.push_back(g.name);
    out.group_channels.push_back(g.channels);
  }
  return setup;
}

}  // namespace

void Validate(const RetrievalEvalOptions& options, std::span<const StreamDefinition> streams,
              std::span<const ModalitySpec> modalities) {
  RetrievalEvaluation unused;
  Resolve(streams, modalities, options, unused);
}

RetrievalEvaluation EvaluateRetrieval(const Dataset& dataset,
                                      std::span<const ModalitySpec> modalities,
                                      const RetrievalEvalOptions& options) {
  RetrievalEvaluation out;
  const Setup setup = Resolve(dataset.streams(), modalities, options, out);
  const std::vector<Modality>& resolved = setup.resolved;
  const size_t from = setup.from, to = setup.to;
  const std::vector<std::vector<Eigen::Index>>& groups = setup.groups;
  const size_t ng = groups.size();

  const std::string& key = options.fit.label_key;
  std::vector<std::string> truth(dataset.size());
  std::map<std::string, size_t> rows;  // true gesture -> row, sorted by name
  for (size_t i = 0; i < dataset.size(); ++i) {
    const std::string* label = dataset[i].FindMetadata(key);
    if (label == nullptr || label->empty()) {
      throw InvalidArgument(fmt::format(
          "demonstration {} has no metadata '{}', expected every demonstration to name its "
          "gesture there (--label-key)",
          dataset[i].id, key));
    }
    truth[i] = *label;
    rows.emplace(*label, 0);
  }
  size_t next = 0;
  for (auto& [name, row] : rows) row = next++;

  // The unshifted `to` trajectories, time-normalised as the model does.
  ImitationModel unshifted;
  unshifted.frames = options.fit.frames;
  unshifted.shift_start = false;
  unshifted.modalities = resolved;

  const std::vector<Fold> folds = MakeFolds(dataset, options.protocol, options.folds);
  std::vector<SegmentResult> results(dataset.size());
  FitOptions fit_options = options.fit;
  fit_options.reporter = nullptr;  // progress is one unit per fold here
  for (size_t f = 0; f < folds.size(); ++f) {
    const Fold& fold = folds[f];
    const FitResult fit = Fit(dataset.Subset(fold.train), modalities, fit_options);
    const ImitationModel& model = fit.model;
    RetrievalFold summary{.name = fold.name,
                          .train = static_cast<int64_t>(fold.train.size()),
                          .test = static_cast<int64_t>(fold.test.size())};
    std::map<std::string, size_t> gesture_of;
    for (size_t g = 0; g < model.gestures.size(); ++g) {
      gesture_of[model.gestures[g].name] = g;
      summary.gestures.push_back(model.gestures[g].name);
      summary.states.push_back(model.gestures[g].hmm.num_states());
    }
    // Training statistics of `to` per gesture: the mean course (x - x_0) and
    // the mean start x_0, both time-normalised.
    const Eigen::Index channels = static_cast<Eigen::Index>(out.to_channels.size());
    std::vector<ToStatistics> stats(
        model.gestures.size(),
        {FrameMatrix::Zero(model.frames, channels), Eigen::RowVectorXd::Zero(channels)});
    for (size_t i : fold.train) {
      const FrameMatrix x = Prepare(unshifted, dataset[i]).modalities[to];
      ToStatistics& s = stats[gesture_of.at(truth[i])];
      const Eigen::RowVectorXd start = x.row(0);
      s.mean_course += (x.rowwise() - start);
      s.mean_start += start;
    }
    for (size_t g = 0; g < stats.size(); ++g) {
      const double n = model.gestures[g].demonstrations;
      stats[g].mean_course /= n;
      stats[g].mean_start /= n;
    }
    ParallelFor(static_cast<int64_t>(fold.test.size()), options.fit.threads, [&](int64_t k) {
      const size_t i = fold.test[static_cast<size_t>(k)];
      const Demonstration& demo = dataset[i];
      SegmentResult& r = results[i];
      r.segment.id = demo.id;
      r.segment.fold = fold.name;
      r.segment.truth = truth[i];
      r.truth_row = rows.at(truth[i]);
      r.segment.absolute.fill(kNaN);
      r.segment.start_given.fill(kNaN);
      for (auto& s : r.sums) s = Sums(ng);
      const Observation x = Prepare(model, demo);
      const Recognition rec = Recognize(model, x, Subset{1} << from);
      const size_t best = rec.best;
      r.segment.recognised = model.gestures[best].name;
      const auto known = gesture_of.find(truth[i]);
      r.segment.modelled = known != gesture_of.end();
      if (!r.segment.modelled) return;
      const size_t g = known->second;
      const FrameMatrix target = Prepare(unshifted, demo).modalities[to];
      const auto retrieved = Retrieve(model, best, demo, from, to, options.reproduce);
      const auto retrieved_true =
          best == g ? retrieved : Retrieve(model, g, demo, from, to, options.reproduce);
      // Each prediction as a course (shifted) and the start placed under it.
      const std::array<std::pair<const FrameMatrix*, const Eigen::RowVectorXd*>, kRetrievalMethods>
          predictions = {{{&retrieved.first, &retrieved.second},
                          {&retrieved_true.first, &retrieved_true.second},
                          {&stats[g].mean_course, &stats[g].mean_start},
                          {&stats[best].mean_course, &stats[best].mean_start}}};
      for (size_t m = 0; m < kRetrievalMethods; ++m) {
        Accumulate(*predictions[m].first, *predictions[m].second, target, groups, r.sums[m],
                   r.segment.absolute[m], r.segment.start_given[m]);
      }
    });
    out.folds.push_back(std::move(summary));
    ProgressTo(options.fit.reporter, "imitate evaluate", static_cast<int64_t>(f + 1),
               static_cast<int64_t>(folds.size()));
  }

  // Pooled per true gesture and overall, in dataset order (deterministic).
  std::vector<std::array<Sums, kRetrievalMethods>> by_row(rows.size(),
                                                          {Sums(ng), Sums(ng), Sums(ng), Sums(ng)});
  std::array<Sums, kRetrievalMethods> all{Sums(ng), Sums(ng), Sums(ng), Sums(ng)};
  out.gestures.resize(rows.size());
  for (const auto& [name, row] : rows) out.gestures[row].gesture = name;
  out.overall.gesture = "overall";
  for (const SegmentResult& r : results) {
    for (RetrievalRow* row : {&out.gestures[r.truth_row], &out.overall}) {
      ++row->segments;
      row->unmodelled += r.segment.modelled ? 0 : 1;
      row->correct += r.segment.modelled && r.segment.recognised == r.segment.truth ? 1 : 0;
    }
    if (!r.segment.modelled) continue;
    for (size_t m = 0; m < kRetrievalMethods; ++m) {
      Add(by_row[r.truth_row][m], r.sums[m]);
      Add(all[m], r.sums[m]);
    }
  }
  for (size_t row = 0; row < rows.size(); ++row) {
    for (size_t m = 0; m < kRetrievalMethods; ++m) {
      out.gestures[row].methods[m] = Finish(by_row[row][m]);
    }
  }
  for (size_t m = 0; m < kRetrievalMethods; ++m) out.overall.methods[m] = Finish(all[m]);
  for (SegmentResult& r : results) out.segments.push_back(std::move(r.segment));
  return out;
}

}  // namespace apprentice::imitation
